# stackpick-cell-sim's bad-input contract (docs/errors.md "stackpick-cell-sim"): every
# configuration value outside its documented range, every bad number on the command line
# and every unusable --out is exit 2 with one stderr line naming the key, the option or
# the folder, before any run starts.  -DEXE=<stackpick-cell-sim> -DWORK=<scratch folder>
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(n 0)
function(expect_error what stderr_has)
  execute_process(COMMAND ${EXE} ${ARGN} WORKING_DIRECTORY ${WORK} TIMEOUT 20
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(REGEX MATCHALL "\n" newlines "${err}")
  list(LENGTH newlines lines)
  string(FIND "${err}" "${stderr_has}" pos)
  if(NOT rc STREQUAL "2" OR NOT lines EQUAL 1 OR pos EQUAL -1)
    message(FATAL_ERROR "${what}: exit '${rc}', ${lines} stderr lines, expected exit 2 and one line with '${stderr_has}':\n${err}")
  endif()
endfunction()
# <file content> | <expected text>
set(cases
  "fps: 1e9|c.yaml: fps: must be in [5, 120] Hz"
  "fps: 1e300|c.yaml: fps: must be in [5, 120] Hz"
  "perception_window: 1e6|c.yaml: perception_window: must be in [0.1, 10] s"
  "servo_rate: 1e7|c.yaml: servo_rate: must be in [50, 2000] Hz"
  "joint_acceleration: 1e-9|c.yaml: joint_acceleration: must be in"
  "stacks_per_box: 6|c.yaml: stacks_per_box: must be in [1, 5]"
  "stacks_per_box: 4294967297|c.yaml: stacks_per_box: must be in [1, 5]"
  "box_fit_tolerance: 1e9|c.yaml: box_fit_tolerance: must be in"
  "seed: -1|c.yaml: seed: must be in [0, 4294967295]"
  "speeds: [0.019, .nan]|c.yaml: speeds[1]: must be finite"
  "fast_table: 2|c.yaml: fast_table: must be true or false"
  "physics_verdict: 2|c.yaml: physics_verdict: must be true or false"
  "descent: sideways|c.yaml: descent: must be belt_synchronised or fixed_point"
  "jaw_length: 0.5|c.yaml: jaw_length: must be < tool_length"
  "base_joint_range: [1.0, -1.0]|c.yaml: base_joint_range: must be [lower, upper] with lower < upper"
  "base_joint_range: [-7.0, 1.0]|c.yaml: base_joint_range[0]: must be in"
  "flange_offset: [0.035]|c.yaml: flange_offset: needs 2 numbers, got 1"
  "box_origin: [-0.75, 0.0, 9.0]|c.yaml: box_origin[2]: must be in"
  "collision_aware: 2|c.yaml: collision_aware: must be true or false"
  "fps_typo: 30|c.yaml: fps_typo: unknown key"
  "- 1\n- 2|c.yaml: top level: must be a map")
foreach(c IN LISTS cases)
  string(FIND "${c}" "|" bar)
  string(SUBSTRING "${c}" 0 ${bar} content)
  math(EXPR rest "${bar} + 1")
  string(SUBSTRING "${c}" ${rest} -1 expected)
  string(REPLACE "\\n" "\n" content "${content}")
  file(WRITE ${WORK}/c.yaml "${content}\n")
  expect_error("--config '${content}'" "${expected}" --config c.yaml --out out)
endforeach()
string(REPEAT "max_attempts: 1\n" 140000 big)
file(WRITE ${WORK}/big.yaml "${big}")
expect_error("a 2 MiB config" "big.yaml: larger than 1048576 bytes" --config big.yaml --out out)
expect_error("--speed nan" "--speed" --speed nan --out out)
expect_error("--descent sideways" "--descent" --descent sideways --out out)
expect_error("--seed -1" "--seed" --seed -1 --out out)
expect_error("--seed 1e23" "--seed" --seed 1e23 --out out)
expect_error("unwritable --out" "/proc/stackpick-none/out" --out /proc/stackpick-none/out)
file(WRITE ${WORK}/mine/notes.txt "mine\n")
expect_error("a foreign non-empty --out" "--force" --out mine)
if(EXISTS ${WORK}/out OR NOT EXISTS ${WORK}/mine/notes.txt)
  message(FATAL_ERROR "a refused run created or changed an output folder")
endif()
message(STATUS "stackpick-cell-sim: bad configuration, arguments and --out refused by name")
