# stackpick tests. Buildable inside the project or alone against an installed copy:
#   cmake -S tests -B build-tests -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.19...3.28)
if(NOT TARGET stackpick::core)
  project(stackpick_tests LANGUAGES CXX)
  enable_testing()
  find_package(stackpick CONFIG REQUIRED OPTIONAL_COMPONENTS vision)
  if(TARGET stackpick::vision)
    set(STACKPICK_HAVE_VISION ON)
  endif()
endif()
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/stackpickTooling.cmake)

find_package(Catch2 3 QUIET)
if(Catch2_FOUND)
  set(_catch_v3 ON)
else()
  find_package(Catch2 2 REQUIRED)
  set(_catch_v3 OFF)
endif()
list(APPEND CMAKE_MODULE_PATH "${Catch2_DIR}")
include(Catch)

add_library(stackpick_test_support INTERFACE)
target_include_directories(stackpick_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stackpick_test_support INTERFACE Catch2::Catch2WithMain)
if(_catch_v3)
  target_compile_definitions(stackpick_test_support INTERFACE STACKPICK_CATCH2_V3)
endif()
# Tests scale their big loops down under the sanitizers; GCC says so with
# __SANITIZE_ADDRESS__, clang 14 does not, hence our own macro.
if(STACKPICK_SANITIZE)
  target_compile_definitions(stackpick_test_support INTERFACE STACKPICK_TEST_SANITIZED=1)
endif()
target_compile_definitions(stackpick_test_support INTERFACE
  STACKPICK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  STACKPICK_SHARED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../shared")

# Modules whose tests need OpenCV (and the simulator, for ground truth); every other
# module is tested against core alone.
set(STACKPICK_VISION_TEST_MODULES vision sim detect tracking)

# stackpick_module_tests(<module>): tests/<module>/*.cpp -> test_<module>, each test case
# discovered by ctest, built as STACKPICK_TEST_CXX_STANDARD (17; the CI sanitizer build
# uses 20, so both standards compile and run without building every test twice).
function(stackpick_module_tests module)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _sources)
    return()
  endif()
  set(_link stackpick::core)
  if(module IN_LIST STACKPICK_VISION_TEST_MODULES)
    if(NOT STACKPICK_HAVE_VISION)
      message(STATUS "stackpick tests: skipping ${module} (no OpenCV)")
      return()
    endif()
    set(_link stackpick::sim)
  endif()
  add_executable(test_${module} ${_sources})
  target_link_libraries(test_${module} PRIVATE ${_link} stackpick_test_support)
  set_target_properties(test_${module} PROPERTIES
    CXX_STANDARD ${STACKPICK_TEST_CXX_STANDARD} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  stackpick_own_target(test_${module})
  catch_discover_tests(test_${module} TEST_PREFIX "${module}: " PROPERTIES LABELS "${module}")
endfunction()

set(STACKPICK_TEST_CXX_STANDARD 17 CACHE STRING "C++ standard of the test executables (17 or 20)")
set_property(CACHE STACKPICK_TEST_CXX_STANDARD PROPERTY STRINGS 17 20)
file(GLOB _module_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _module_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_dir} AND NOT _dir MATCHES "^(support|package|data|fuzz)$")
    stackpick_module_tests(${_dir})
  endif()
endforeach()

# tests/collision checks its distances against FCL (MoveIt's checker) when installed.
if(TARGET test_collision)
  target_link_libraries(test_collision PRIVATE stackpick::collision)
  find_package(fcl QUIET)
  if(fcl_FOUND)
    target_link_libraries(test_collision PRIVATE fcl)
    target_compile_definitions(test_collision PRIVATE STACKPICK_HAVE_FCL=1)
  else()
    message(STATUS "stackpick tests: FCL not found (libfcl-dev), collision cross-checks skipped")
  endif()
endif()

# Every public header compiles on its own: one generated translation unit per header.
# (A compile-only check: the sanitizer build skips it, STACKPICK_HEADER_CHECK=OFF.)
option(STACKPICK_HEADER_CHECK "Compile every public header on its own" ON)
if(STACKPICK_HEADER_CHECK)
get_target_property(_core_inc stackpick::core INTERFACE_INCLUDE_DIRECTORIES)
set(_inc_root "${CMAKE_CURRENT_SOURCE_DIR}/../include")
file(GLOB_RECURSE _headers CONFIGURE_DEPENDS RELATIVE ${_inc_root} ${_inc_root}/stackpick/*.hpp)
set(_core_tus "")
set(_vision_tus "")
foreach(_h IN LISTS _headers)
  string(MAKE_C_IDENTIFIER "${_h}" _id)
  set(_tu "${CMAKE_CURRENT_BINARY_DIR}/selfcontained/${_id}.cpp")
  file(CONFIGURE OUTPUT "${_tu}" CONTENT "#include <${_h}>\n#include <${_h}>  // include guard\n")
  if(_h MATCHES "^stackpick/(vision|sim)(/|\\.hpp)")
    list(APPEND _vision_tus "${_tu}")
  else()
    list(APPEND _core_tus "${_tu}")
  endif()
endforeach()
add_library(stackpick_selfcontained_core OBJECT ${_core_tus})
target_link_libraries(stackpick_selfcontained_core PRIVATE stackpick::core)
stackpick_own_target(stackpick_selfcontained_core)
if(STACKPICK_HAVE_VISION AND _vision_tus)
  add_library(stackpick_selfcontained_vision OBJECT ${_vision_tus})
  target_link_libraries(stackpick_selfcontained_vision PRIVATE stackpick::sim)
  stackpick_own_target(stackpick_selfcontained_vision)
endif()
# C++20 with the dev warnings: the umbrella headers in one TU each (self-containment is
# the C++17 check above; the tests themselves run as C++20 in the sanitizer build).
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/selfcontained/umbrella_core_cxx20.cpp" CONTENT "#include <stackpick/core.hpp>\n")
add_library(stackpick_umbrella_cxx20 OBJECT "${CMAKE_CURRENT_BINARY_DIR}/selfcontained/umbrella_core_cxx20.cpp")
target_link_libraries(stackpick_umbrella_cxx20 PRIVATE stackpick::core)
if(STACKPICK_HAVE_VISION)
  file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/selfcontained/umbrella_vision_cxx20.cpp" CONTENT "#include <stackpick/vision.hpp>\n#include <stackpick/sim.hpp>\n")
  target_sources(stackpick_umbrella_cxx20 PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/selfcontained/umbrella_vision_cxx20.cpp")
  target_link_libraries(stackpick_umbrella_cxx20 PRIVATE stackpick::sim)
endif()
set_target_properties(stackpick_umbrella_cxx20 PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
stackpick_own_target(stackpick_umbrella_cxx20)
endif()

# The installed package, used from two consumer projects (only inside the project build).
if(TARGET stackpick_core AND STACKPICK_INSTALL)
  set(_prefix "${CMAKE_CURRENT_BINARY_DIR}/package-prefix")
  add_test(NAME "package: install into a temporary prefix"
    COMMAND ${CMAKE_COMMAND} -E env DESTDIR= ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${_prefix})
  set_tests_properties("package: install into a temporary prefix" PROPERTIES FIXTURES_SETUP stackpick_installed LABELS package)
  add_test(NAME "package: core-only consumer without OpenCV"
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
      ${CMAKE_CURRENT_SOURCE_DIR}/package/core_consumer ${CMAKE_CURRENT_BINARY_DIR}/package/core_consumer
      --build-generator ${CMAKE_GENERATOR} --build-noclean
      --build-options -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
        -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release
      --test-command core_consumer)
  set_tests_properties("package: core-only consumer without OpenCV" PROPERTIES FIXTURES_REQUIRED stackpick_installed LABELS package)
  if(STACKPICK_HAVE_VISION)
    add_test(NAME "package: vision consumer"
      COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
        ${CMAKE_CURRENT_SOURCE_DIR}/package/vision_consumer ${CMAKE_CURRENT_BINARY_DIR}/package/vision_consumer
        --build-generator ${CMAKE_GENERATOR} --build-noclean
        --build-options -DCMAKE_PREFIX_PATH=${_prefix}
          -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release
        --test-command vision_consumer)
    set_tests_properties("package: vision consumer" PROPERTIES FIXTURES_REQUIRED stackpick_installed LABELS package)
  endif()
  find_program(STACKPICK_PKG_CONFIG pkg-config)
  if(STACKPICK_PKG_CONFIG)
    add_test(NAME "package: pkg-config consumer"
      COMMAND ${CMAKE_COMMAND} -DPKG_CONFIG=${STACKPICK_PKG_CONFIG} -DPREFIX=${_prefix} -DCXX=${CMAKE_CXX_COMPILER}
        -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/package/core_consumer/main.cpp -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package/pkgconfig
        -P ${CMAKE_CURRENT_SOURCE_DIR}/package/pkgconfig_consumer.cmake)
    set_tests_properties("package: pkg-config consumer" PROPERTIES FIXTURES_REQUIRED stackpick_installed LABELS package)
  endif()
  add_test(NAME "package: unknown component is refused"
    COMMAND ${CMAKE_COMMAND} -DPREFIX=${_prefix} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package/bad_component
      -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/package/bad_component -P ${CMAKE_CURRENT_SOURCE_DIR}/package/expect_configure_failure.cmake)
  set_tests_properties("package: unknown component is refused" PROPERTIES FIXTURES_REQUIRED stackpick_installed LABELS package)
endif()

# The servo's agreement with Orocos KDL (tests/servo/test_kdl.cpp), when KDL is installed.
# Default instruction set only: KDL passes Eigen objects across its ABI.
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND AND TARGET test_servo)
  target_compile_definitions(test_servo PRIVATE STACKPICK_HAVE_KDL=1)
  target_include_directories(test_servo SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(test_servo PRIVATE ${orocos_kdl_LIBRARIES})
endif()
