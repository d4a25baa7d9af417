# API reference: `cmake --build <dir> --target docs` when doxygen is installed.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(STACKPICK_DOXYGEN_INPUT "${PROJECT_SOURCE_DIR}/include")
  set(STACKPICK_DOXYGEN_OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/api")
  configure_file(Doxyfile.in "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile" @ONLY)
  add_custom_target(docs
    COMMAND ${DOXYGEN_EXECUTABLE} "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile"
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
    COMMENT "Doxygen API reference -> ${STACKPICK_DOXYGEN_OUTPUT}/html/index.html"
    VERBATIM)
endif()

# The API reference must build without warnings on our headers.
if(DOXYGEN_FOUND AND STACKPICK_BUILD_TESTS)
  add_test(NAME "docs: doxygen is warning-free"
    COMMAND ${CMAKE_COMMAND} -DDOXYGEN=${DOXYGEN_EXECUTABLE} -DDOXYFILE=${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
      -DLOG=${CMAKE_CURRENT_BINARY_DIR}/doxygen-warnings.log -P ${CMAKE_CURRENT_SOURCE_DIR}/check_doxygen.cmake
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties("docs: doxygen is warning-free" PROPERTIES LABELS docs)
endif()

# The module graph of docs/architecture.md holds on include/ (and the checker finds a
# header that breaks it).
if(STACKPICK_BUILD_TESTS)
  add_test(NAME "docs: include rules of the module graph"
    COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_include_rules.cmake)
  add_test(NAME "docs: include-rule checker finds violations"
    COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/tests/data/include_rules_bad
      -P ${PROJECT_SOURCE_DIR}/cmake/check_include_rules.cmake)
  set_tests_properties("docs: include rules of the module graph" PROPERTIES LABELS docs)
  set_tests_properties("docs: include-rule checker finds violations" PROPERTIES LABELS docs
    PASS_REGULAR_EXPRESSION "4 include-rule violation\\(s\\)")
endif()
