# stackpick: header-only C++17 library for picking compressible stacks off a moving
# conveyor and packing them into inclined boxes. See README.md.
cmake_minimum_required(VERSION 3.19...3.28)
project(stackpick VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Conveyor stack picking: perception, motion, servoing, packing")

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(STACKPICK_TOP_LEVEL ON)
else()
  set(STACKPICK_TOP_LEVEL OFF)
endif()

option(STACKPICK_BUILD_TESTS "Build the tests" ${STACKPICK_TOP_LEVEL})
option(STACKPICK_BUILD_EXAMPLES "Build the examples" ${STACKPICK_TOP_LEVEL})
option(STACKPICK_BUILD_BENCHMARKS "Build the benchmarks" ${STACKPICK_TOP_LEVEL})
option(STACKPICK_INSTALL "Generate install rules" ${STACKPICK_TOP_LEVEL})
option(STACKPICK_WITH_VISION "Provide stackpick::vision and stackpick::sim (need OpenCV)" ON)
option(STACKPICK_DEV_WARNINGS "Our own code: -Wall -Wextra -Wpedantic -Wshadow -Wconversion as errors" OFF)
set(STACKPICK_SANITIZE "" CACHE STRING "Sanitizers for tests/examples, e.g. address,undefined")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)

find_package(Eigen3 REQUIRED NO_MODULE)
if(Eigen3_VERSION VERSION_LESS 3.3)
  message(FATAL_ERROR "stackpick needs Eigen >= 3.3, found ${Eigen3_VERSION}")
endif()

add_library(stackpick_core INTERFACE)
add_library(stackpick::core ALIAS stackpick_core)
set_target_properties(stackpick_core PROPERTIES EXPORT_NAME core)
target_include_directories(stackpick_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(stackpick_core INTERFACE Eigen3::Eigen)
target_compile_features(stackpick_core INTERFACE cxx_std_17)

# stackpick::collision: capsule/box distances, the UR10 collision model and the cell's
# obstacles (Eigen only; FCL is a test/benchmark peer, never a dependency).
add_library(stackpick_collision INTERFACE)
add_library(stackpick::collision ALIAS stackpick_collision)
set_target_properties(stackpick_collision PROPERTIES EXPORT_NAME collision)
target_link_libraries(stackpick_collision INTERFACE stackpick_core)

set(STACKPICK_HAVE_VISION OFF)
if(STACKPICK_WITH_VISION)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs calib3d)
  if(OpenCV_FOUND)
    set(STACKPICK_HAVE_VISION ON)
    add_library(stackpick_vision INTERFACE)
    add_library(stackpick::vision ALIAS stackpick_vision)
    set_target_properties(stackpick_vision PROPERTIES EXPORT_NAME vision)
    target_link_libraries(stackpick_vision INTERFACE stackpick_core
      opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
    target_include_directories(stackpick_vision SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
    # The RGB-D simulator: OpenCV like vision, and vision's camera model (one projection
    # code path); kept apart so production code that links vision does not get it.
    add_library(stackpick_sim INTERFACE)
    add_library(stackpick::sim ALIAS stackpick_sim)
    set_target_properties(stackpick_sim PROPERTIES EXPORT_NAME sim)
    target_link_libraries(stackpick_sim INTERFACE stackpick_vision)
  else()
    message(STATUS "stackpick: OpenCV not found, stackpick::vision and stackpick::sim are not provided")
  endif()
endif()

add_library(stackpick_all INTERFACE)
add_library(stackpick::stackpick ALIAS stackpick_all)
set_target_properties(stackpick_all PROPERTIES EXPORT_NAME stackpick)
target_link_libraries(stackpick_all INTERFACE stackpick_core)
target_link_libraries(stackpick_all INTERFACE stackpick_collision)
if(STACKPICK_HAVE_VISION)
  target_link_libraries(stackpick_all INTERFACE stackpick_vision)
endif()

include(stackpickTooling)

if(STACKPICK_INSTALL)
  include(stackpickInstall)
endif()

if(STACKPICK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STACKPICK_BUILD_EXAMPLES)
  if(NOT STACKPICK_BUILD_TESTS)
    enable_testing()
  endif()
  add_subdirectory(examples)
endif()
if(STACKPICK_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

add_subdirectory(docs)
