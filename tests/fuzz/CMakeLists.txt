# stackpick libFuzzer targets: a CMake project of its own, built with clang only
# (scripts/fuzz configures it in build/fuzz). tests/CMakeLists.txt skips this folder, so
# the normal GCC build never sees it.
#   CXX=clang++-14 cmake -S tests/fuzz -B build/fuzz -G Ninja && cmake --build build/fuzz
cmake_minimum_required(VERSION 3.19...3.28)
project(stackpick_fuzz LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "stackpick fuzz targets need clang (libFuzzer): CXX=clang++-14")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

set(_root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(STACKPICK_FUZZ_SANITIZE "fuzzer,address,undefined" CACHE STRING "-fsanitize= for the fuzz targets")

add_library(stackpick_fuzz_common INTERFACE)
target_include_directories(stackpick_fuzz_common INTERFACE ${_root}/include ${_root}/examples/detect
                           ${_root}/examples/cell_sim ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stackpick_fuzz_common INTERFACE Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
                      CLI11::CLI11)
target_include_directories(stackpick_fuzz_common SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})

# stackpick_fuzzer(<name> <source> [defines...])
function(stackpick_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE stackpick_fuzz_common)
  target_compile_definitions(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=${STACKPICK_FUZZ_SANITIZE} -fno-sanitize-recover=all
                         -fno-omit-frame-pointer -Wall -Wextra)
  target_link_options(${name} PRIVATE -fsanitize=${STACKPICK_FUZZ_SANITIZE})
endfunction()

stackpick_fuzzer(fuzz_camera_file fuzz_camera_file.cpp)
stackpick_fuzzer(fuzz_detect_params fuzz_detect_params.cpp)
stackpick_fuzzer(fuzz_cell_config fuzz_cell_config.cpp)
stackpick_fuzzer(fuzz_sequence_csv fuzz_sequence_csv.cpp)
stackpick_fuzzer(fuzz_detect_hw fuzz_detect.cpp)
stackpick_fuzzer(fuzz_detect_edges fuzz_detect.cpp STACKPICK_FUZZ_EDGES)
stackpick_fuzzer(fuzz_detect_args fuzz_detect_args.cpp)
# The detection and argument targets go without comparison tracing (trace-cmp, part of
# -fsanitize=fuzzer): it spent over half of the detection targets' time (a fifth of the
# argument target's) in __sanitizer_cov_trace_cmp8 on the plane fit's and the ray
# table's inlined 3x3 Eigen products, whose branches depend on nothing in the input.
# Edge coverage still guides them, ASan and UBSan are unchanged, and option names are
# still found through the sanitizers' strcmp/memcmp hooks (the seed corpus has them all).
# The file targets keep it: their own checks compare numbers from the file.
foreach(_t fuzz_detect_hw fuzz_detect_edges fuzz_detect_args)
  target_compile_options(${_t} PRIVATE -fno-sanitize-coverage=trace-cmp)
endforeach()

# The seed generator (no fuzzing instrumentation): make_seeds corpus/
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE stackpick_fuzz_common)
