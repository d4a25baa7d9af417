# stackpick-detect: the perception pipeline on files (docs/cell-model.md "The detection
# command"), plus the contract tests: good input gives the documented JSON, bad input
# exit code 2 with one line on stderr naming the file and field, and nothing on stdout.
if(NOT STACKPICK_HAVE_VISION)
  return()
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(stackpick-detect main.cpp)
target_link_libraries(stackpick-detect PRIVATE stackpick::vision nlohmann_json::nlohmann_json CLI11::CLI11)
stackpick_own_target(stackpick-detect)

add_executable(stackpick-detect-fixtures fixtures.cpp)
target_link_libraries(stackpick-detect-fixtures PRIVATE stackpick::vision)
stackpick_own_target(stackpick-detect-fixtures)

set(_fx ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
file(MAKE_DIRECTORY ${_fx})
add_test(NAME "example: stackpick-detect fixtures" COMMAND stackpick-detect-fixtures ${_fx})
set_tests_properties("example: stackpick-detect fixtures" PROPERTIES FIXTURES_SETUP detect_files LABELS example)

# stackpick_detect_case(<name> <EXPECT json|error> <extra -D...> ARGS ...)
function(stackpick_detect_case name expect extra)
  cmake_parse_arguments(C "" "" "ARGS" ${ARGN})
  string(REPLACE ";" "|" _args "${C_ARGS}")
  add_test(NAME "example: stackpick-detect ${name}"
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-detect> -DWORKDIR=${_fx} -DEXPECT=${expect}
            "-DARGS=${_args}" ${extra} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_detect.cmake)
  set_tests_properties("example: stackpick-detect ${name}" PROPERTIES FIXTURES_REQUIRED detect_files LABELS example)
endfunction()

set(_good --camera camera.yaml --color color.png --depth depth.png)
stackpick_detect_case("single frame JSON" json "-DMIN_NOTCHES=5" ARGS ${_good} --overlay overlay.png)
stackpick_detect_case("edges pipeline" json "-DMIN_NOTCHES=5" ARGS ${_good} --pipeline edges)
stackpick_detect_case("params file and --json" json "-DMIN_NOTCHES=5;-DJSON_FILE=out.json"
  ARGS ${_good} --params params.yaml --json out.json)
stackpick_detect_case("sequence with conveyor velocity" json "-DMIN_NOTCHES=5;-DVELOCITY=1"
  ARGS --camera camera.yaml --sequence frames.csv)
stackpick_detect_case("missing colour file" error "-DSTDERR_HAS=nothere.png: image" ARGS --camera camera.yaml --color nothere.png --depth depth.png)
stackpick_detect_case("grey colour image" error "-DSTDERR_HAS=grey.png: image" ARGS --camera camera.yaml --color grey.png --depth depth.png)
stackpick_detect_case("8-bit depth image" error "-DSTDERR_HAS=depth8.png: image" ARGS --camera camera.yaml --color color.png --depth depth8.png)
stackpick_detect_case("size mismatch" error "-DSTDERR_HAS=depth_small.png: size" ARGS --camera camera.yaml --color color.png --depth depth_small.png)
stackpick_detect_case("all-zero depth" error "-DSTDERR_HAS=depth_zero.png: image" ARGS --camera camera.yaml --color color.png --depth depth_zero.png)
stackpick_detect_case("camera without intrinsics" error "-DSTDERR_HAS=camera_no_matrix.yaml: camera_matrix" ARGS --camera camera_no_matrix.yaml --color color.png --depth depth.png)
stackpick_detect_case("non-finite camera number" error "-DSTDERR_HAS=camera_nan.yaml: depth_scale" ARGS --camera camera_nan.yaml --color color.png --depth depth.png)
stackpick_detect_case("missing camera file" error "-DSTDERR_HAS=nocamera.yaml" ARGS --camera nocamera.yaml --color color.png --depth depth.png)
stackpick_detect_case("bad csv header" error "-DSTDERR_HAS=bad_header.csv: header" ARGS --camera camera.yaml --sequence bad_header.csv)
stackpick_detect_case("bad csv timestamp" error "-DSTDERR_HAS=bad_row.csv: line 2: timestamp" ARGS --camera camera.yaml --sequence bad_row.csv)
stackpick_detect_case("missing sequence image" error "-DSTDERR_HAS=nothere.png: image" ARGS --camera camera.yaml --sequence missing_image.csv)
stackpick_detect_case("unknown parameter" error "-DSTDERR_HAS=params_unknown.yaml: hardware.bilateral_size" ARGS ${_good} --params params_unknown.yaml)
stackpick_detect_case("bad parameter value" error "-DSTDERR_HAS=params_bad.yaml: params.gaussian_ksize" ARGS ${_good} --params params_bad.yaml)
stackpick_detect_case("no input images" error "-DSTDERR_HAS=--color" ARGS --camera camera.yaml)

# Damaged files at every file boundary: the OpenCV YAML hang shapes kept by the fuzzer,
# two more short ones, 100 000-deep JSON/YAML nesting and a 2 MiB file, as --camera and
# as --params (docs/errors.md "File readers").
set(_hangs ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/fuzz/known_hangs)
foreach(_which camera params)
  if(_which STREQUAL "camera")
    set(_args "--camera|@FILE@|--color|color.png|--depth|depth.png")
  else()
    set(_args "--camera|camera.yaml|--params|@FILE@|--color|color.png|--depth|depth.png")
  endif()
  add_test(NAME "example: stackpick-detect damaged --${_which} files"
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:stackpick-detect> -DWORKDIR=${_fx} "-DARGS=${_args}"
            "-DINPUTS=${_hangs}/camera_file|${_hangs}/detect_params" -DGENERATE=ON
            -P ${CMAKE_CURRENT_SOURCE_DIR}/../support/check_bad_inputs.cmake)
  set_tests_properties("example: stackpick-detect damaged --${_which} files" PROPERTIES FIXTURES_REQUIRED detect_files LABELS example)
endforeach()

# Values out of their physical ranges, numbers that must not wrap, outputs that cannot be
# written, and messages that must name the file and the field (docs/errors.md).
stackpick_detect_case("principal point far outside the image" error "-DSTDERR_HAS=camera_pp.yaml: camera_matrix: principal point cx"
  ARGS --camera camera_pp.yaml --color color.png --depth depth.png)
stackpick_detect_case("focal length 1e-300" error "-DSTDERR_HAS=camera_fx.yaml: camera_matrix: focal length fx"
  ARGS --camera camera_fx.yaml --color color.png --depth depth.png)
stackpick_detect_case("8-bit matrix type" error "-DSTDERR_HAS=camera_dt.yaml: camera_matrix.dt: must be d or f"
  ARGS --camera camera_dt.yaml --color color.png --depth depth.png)
stackpick_detect_case("image_width 2147483647" error "-DSTDERR_HAS=camera_wide.yaml: image_width: must be in [16, 16384] px"
  ARGS --camera camera_wide.yaml --color color.png --depth depth.png)
stackpick_detect_case("default ROI on a tiny camera" error "-DSTDERR_HAS=camera_tiny.yaml: image_width/image_height: the detector's roi"
  ARGS --camera camera_tiny.yaml --color tiny_color.png --depth tiny_depth.png)
stackpick_detect_case("PNG header claiming 100000x100000" error "-DSTDERR_HAS=huge_header.png: size: 100000x100000"
  ARGS --camera camera.yaml --color huge_header.png --depth depth.png)
stackpick_detect_case("libpng warning stays off stderr" json "-DMIN_NOTCHES=5;-DSTDERR_EMPTY=1"
  ARGS --camera camera.yaml --color warn.png --depth depth.png)
stackpick_detect_case("envelope thickness 1e300" error "-DSTDERR_HAS=params_thick.yaml: cell.envelope_thickness: must be in"
  ARGS ${_good} --params params_thick.yaml)
stackpick_detect_case("top-level list as params" error "-DSTDERR_HAS=params_list.yaml: top level: must be a map"
  ARGS ${_good} --params params_list.yaml)
stackpick_detect_case("subnormal timestamp is a number" json "-DMIN_NOTCHES=5"
  ARGS --camera camera.yaml --sequence frames_tiny_ts.csv)
stackpick_detect_case("sequence over 100000 frames" error "-DSTDERR_HAS=frames_too_many.csv: line 100002: more than 100000 frames"
  ARGS --camera camera.yaml --sequence frames_too_many.csv)
stackpick_detect_case("unwritable --json" error "-DSTDERR_HAS=/proc/stackpick-none/out.json: cannot be written"
  ARGS ${_good} --json /proc/stackpick-none/out.json)
