# Install rules: headers, the export sets (core apart from vision and sim, so that a
# core-only consumer never needs OpenCV), the package config with components, and pkg-config.
include(CMakePackageConfigHelpers)

set(STACKPICK_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/stackpick" CACHE STRING
    "Where stackpickConfig.cmake is installed, relative to the prefix")

install(DIRECTORY include/stackpick DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")

install(TARGETS stackpick_core stackpick_collision EXPORT stackpickCoreTargets)
install(EXPORT stackpickCoreTargets NAMESPACE stackpick::
        FILE stackpickCoreTargets.cmake DESTINATION ${STACKPICK_CMAKE_DIR})
if(STACKPICK_HAVE_VISION)
  install(TARGETS stackpick_vision stackpick_sim stackpick_all EXPORT stackpickVisionTargets)
  install(EXPORT stackpickVisionTargets NAMESPACE stackpick::
          FILE stackpickVisionTargets.cmake DESTINATION ${STACKPICK_CMAKE_DIR})
endif()

configure_package_config_file(cmake/stackpickConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/stackpickConfig.cmake"
  INSTALL_DESTINATION ${STACKPICK_CMAKE_DIR})
if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.14)
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/stackpickConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
endif()
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/stackpickConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/stackpickConfigVersion.cmake"
        DESTINATION ${STACKPICK_CMAKE_DIR})

# pkg-config: stackpick (core, Eigen) and stackpick-vision (adds OpenCV).
configure_file(cmake/stackpick.pc.in "${CMAKE_CURRENT_BINARY_DIR}/stackpick.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/stackpick.pc"
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
if(STACKPICK_HAVE_VISION)
  configure_file(cmake/stackpick-vision.pc.in "${CMAKE_CURRENT_BINARY_DIR}/stackpick-vision.pc" @ONLY)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/stackpick-vision.pc"
          DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
endif()
