# stackpick benchmarks (Google Benchmark): one executable per module, <module>_bench.cpp.
# Peers (Orocos KDL; OpenCV for the thesis-faithful perception chain) are optional and
# only ever used here. Buildable alone against an installed copy.
cmake_minimum_required(VERSION 3.19...3.28)
if(NOT TARGET stackpick::core)
  project(stackpick_benchmarks LANGUAGES CXX)
  find_package(stackpick CONFIG REQUIRED OPTIONAL_COMPONENTS vision)
  if(TARGET stackpick::vision)
    set(STACKPICK_HAVE_VISION ON)
  endif()
endif()
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/stackpickTooling.cmake)

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "stackpick benchmarks: Google Benchmark not found (apt-get install libbenchmark-dev), skipped")
  return()
endif()
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  message(STATUS "stackpick benchmarks: Orocos KDL ${orocos_kdl_VERSION} found, peer comparisons on")
  # A prebuilt KDL (Debian's: no -march) passes Eigen objects across its ABI; with
  # -march=native (AVX, AVX-512) Eigen's alignment here would differ from the
  # library's and the agreement checks read garbage. Every benchmark links KDL, so
  # this directory keeps the default instruction set.
  if(CMAKE_CXX_FLAGS MATCHES "-march=|-mavx")
    string(REGEX REPLACE "-march=[^ ]*|-mavx[^ ]*" "" CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS}")
    message(STATUS "stackpick benchmarks: -march/-mavx dropped from CMAKE_CXX_FLAGS (KDL's Eigen ABI)")
  endif()
endif()

set(STACKPICK_VISION_BENCHES vision sim detect tracking)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(_src IN LISTS _benches)
  get_filename_component(_name ${_src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" _module ${_name})
  if(_module IN_LIST STACKPICK_VISION_BENCHES)
    if(NOT STACKPICK_HAVE_VISION)
      continue()
    endif()
    set(_link stackpick::sim)
  else()
    set(_link stackpick::core)
  endif()
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE ${_link} benchmark::benchmark)
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  if(orocos_kdl_FOUND)
    target_compile_definitions(${_name} PRIVATE STACKPICK_HAVE_KDL=1)
    target_include_directories(${_name} SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(${_name} PRIVATE ${orocos_kdl_LIBRARIES})
  endif()
  stackpick_own_target(${_name})
endforeach()

# collision_bench runs FCL (MoveIt's checker) side by side when it is installed.
if(TARGET collision_bench)
  find_package(fcl QUIET)
  if(fcl_FOUND)
    target_link_libraries(collision_bench PRIVATE fcl)
    target_compile_definitions(collision_bench PRIVATE STACKPICK_HAVE_FCL=1)
  endif()
endif()

# detect_bench times the harder scenes the accuracy tests score (their shared set-up).
if(TARGET detect_bench)
  target_include_directories(detect_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../tests/detect)
endif()
