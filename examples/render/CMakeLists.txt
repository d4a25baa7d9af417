# stackpick-render: writes simulated RGB-D frames of the reference cell (one scene or a
# sequence) with their exact ground truth, in the cell-model file formats.
if(NOT STACKPICK_HAVE_VISION)
  return()
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(stackpick-render ${CMAKE_CURRENT_SOURCE_DIR}/stackpick_render.cpp)
target_link_libraries(stackpick-render PRIVATE stackpick::sim nlohmann_json::nlohmann_json CLI11::CLI11)
stackpick_own_target(stackpick-render)

# Smoke test: a short sequence (with a separate depth stream and a lens) into a scratch folder.
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke)
add_test(NAME "example: stackpick-render"
  COMMAND stackpick-render --out ${_scratch}/sequence --frames 3 --fps 15 --seed 3 --glare --clutter
          --distortion=-0.05,0.06,0.0005,-0.0005,-0.02 --separate-depth --check)
set_tests_properties("example: stackpick-render" PROPERTIES LABELS example)

# Output safety and refused numbers (docs/errors.md "stackpick-render").
add_test(NAME "example: stackpick-render outputs are replaced whole or not at all"
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-render> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/outputs
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_render_outputs.cmake)
set_tests_properties("example: stackpick-render outputs are replaced whole or not at all" PROPERTIES LABELS example)
