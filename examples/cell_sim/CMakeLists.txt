# stackpick-cell-sim: the whole cell in simulation with the thesis's Table 6.2 report
# (docs/cell-sim.md). ./scripts/demo runs it.
if(NOT STACKPICK_HAVE_VISION)
  return()
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(stackpick-cell-sim main.cpp)
target_link_libraries(stackpick-cell-sim PRIVATE stackpick::sim nlohmann_json::nlohmann_json CLI11::CLI11)
stackpick_own_target(stackpick-cell-sim)

# Smoke test: one speed, 2 cycles, thesis timing only; report.json must exist and parse.
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke)
add_test(NAME "example: stackpick-cell-sim (one speed, 2 cycles)"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-cell-sim> -DOUT=${_scratch}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cell_sim.cmake)
set_tests_properties("example: stackpick-cell-sim (one speed, 2 cycles)" PROPERTIES LABELS example TIMEOUT 300)

# The judge and the waits: the fixed-point descent's notch contact, a gripper slower than
# the grasp window, empty perception windows (check_cell_sim_judge.cmake).
foreach(_case fixed_point slow_gripper empty_window)
  add_test(NAME "example: stackpick-cell-sim judge: ${_case}"
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-cell-sim> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/judge_${_case}
            -DCASE=${_case} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cell_sim_judge.cmake)
  set_tests_properties("example: stackpick-cell-sim judge: ${_case}" PROPERTIES LABELS example TIMEOUT 300)
endforeach()

# The joint-limit table's bars (docs/cell-sim.md "Judging by physics"): two stacks at one
# speed, every stack placed, zero collisions, the joint speed and acceleration limits held
# on every sample, grip margin >= 1.
add_test(NAME "example: stackpick-cell-sim bars: joint-limit table"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-cell-sim> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bars
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cell_sim_bars.cmake)
set_tests_properties("example: stackpick-cell-sim bars: joint-limit table" PROPERTIES LABELS example TIMEOUT 300)

# Bad configuration values, arguments and output folders (docs/errors.md), and the
# damaged-file inputs of the other loaders as --config.
add_test(NAME "example: stackpick-cell-sim refuses bad configuration, arguments and --out"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-cell-sim> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/errors
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cell_sim_errors.cmake)
set_tests_properties("example: stackpick-cell-sim refuses bad configuration, arguments and --out" PROPERTIES LABELS example)
set(_hangs ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/fuzz/known_hangs)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/damaged)
add_test(NAME "example: stackpick-cell-sim damaged --config files"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-cell-sim> -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/damaged
          "-DARGS=--config|@FILE@|--out|out" "-DINPUTS=${_hangs}/camera_file|${_hangs}/detect_params" -DGENERATE=ON
          -P ${CMAKE_CURRENT_SOURCE_DIR}/../support/check_bad_inputs.cmake)
set_tests_properties("example: stackpick-cell-sim damaged --config files" PROPERTIES LABELS example)
