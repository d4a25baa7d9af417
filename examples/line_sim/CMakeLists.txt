# stackpick-line-sim: several timed arms along one belt, dispatch policies, sizing
# (docs/line.md). Needs only stackpick::core, CLI11 and nlohmann json.
find_package(nlohmann_json 3 QUIET)
find_package(CLI11 QUIET)
if(NOT nlohmann_json_FOUND OR NOT CLI11_FOUND)
  message(STATUS "stackpick-line-sim: skipped (needs CLI11 and nlohmann_json)")
  return()
endif()

add_executable(stackpick-line-sim main.cpp)
target_link_libraries(stackpick-line-sim PRIVATE stackpick::core stackpick::collision nlohmann_json::nlohmann_json CLI11::CLI11)
stackpick_own_target(stackpick-line-sim)

# Smoke test: 10 simulated minutes, 4 arms at 0.024 m/s; report.json must parse and
# account for every stack.
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke)
add_test(NAME "example: stackpick-line-sim (10 min, 4 arms)"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-line-sim> -DOUT=${_scratch}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_line_sim.cmake)
set_tests_properties("example: stackpick-line-sim (10 min, 4 arms)" PROPERTIES LABELS example TIMEOUT 300)

# Full fidelity against the timed model fitted to it: 3 arms at 0.024 m/s (fewer than the
# line needs, so the packed count depends on the cycle times), 15 simulated minutes.
add_test(NAME "example: stackpick-line-sim full fidelity and timed agree within 2 %"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-line-sim> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/agreement
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_line_agreement.cmake)
set_tests_properties("example: stackpick-line-sim full fidelity and timed agree within 2 %" PROPERTIES LABELS example
                     TIMEOUT 600)
