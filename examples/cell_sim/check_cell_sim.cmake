# Runs stackpick-cell-sim on one speed for two cycles into OUT and checks that
# report.json exists, parses and reports two placed stacks, and that the physics judge's
# figures are in it. The picks are judged by geometry alone here (physics_verdict: false:
# the physics findings are counted, not judged), so the report's plumbing is tested
# whatever the cell's collisions (docs/cell-sim.md "Judging by physics").
file(REMOVE_RECURSE ${OUT})
file(WRITE ${OUT}.geometry.yaml "physics_verdict: false\n")
execute_process(COMMAND ${EXE} --out ${OUT} --speed 0.019 --stacks 2 --no-fast --config ${OUT}.geometry.yaml
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "stackpick-cell-sim exited with ${rc}\n${err}")
endif()
if(NOT EXISTS ${OUT}/report.json)
  message(FATAL_ERROR "no report.json in ${OUT}")
endif()
file(READ ${OUT}/report.json json)
string(JSON placed ERROR_VARIABLE jerr GET "${json}" runs 0 placed)
if(jerr)
  message(FATAL_ERROR "report.json does not parse: ${jerr}")
endif()
if(NOT placed EQUAL 2)
  message(FATAL_ERROR "report.json: runs[0].placed is ${placed}, expected 2")
endif()
foreach(key collisions min_clearance_m min_notch_clearance_m grip_margin notch_contacts descent)
  string(JSON v ERROR_VARIABLE jerr GET "${json}" runs 0 ${key})
  if(jerr)
    message(FATAL_ERROR "report.json: runs[0] has no ${key}")
  endif()
endforeach()
# The belt-synchronised descent (default) keeps the jaws clear of the moving notch plate.
string(JSON notch GET "${json}" runs 0 min_notch_clearance_m)
string(JSON contacts GET "${json}" runs 0 notch_contacts)
if(NOT notch GREATER 0 OR NOT contacts EQUAL 0)
  message(FATAL_ERROR "belt-synchronised descent: min_notch_clearance_m ${notch}, notch_contacts ${contacts}")
endif()
foreach(f report.md tcp_top.svg tcp_side.svg joint_velocities.svg velocity_estimate.svg overlay_0.019.png)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
message(STATUS "stackpick-cell-sim smoke test: 2 stacks placed, report.json parses, notch clearance ${notch} m")

# A full disk while the report is written (simulated with `ulimit -f`): exit != 0 naming
# the file, and the previous report folder unchanged.
file(SHA256 ${OUT}/report.json before)
file(WRITE ${OUT}.limited.sh "ulimit -f 16 || exit 99\nexec \"$@\"\n")
execute_process(COMMAND sh ${OUT}.limited.sh ${EXE} --out ${OUT} --speed 0.019 --stacks 1 --no-fast
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${err}" "cannot be written" named)
if(rc EQUAL 0 OR named EQUAL -1)
  message(FATAL_ERROR "a report that cannot be written: exit ${rc}, stderr: ${err}")
endif()
file(SHA256 ${OUT}/report.json after)
if(NOT before STREQUAL after)
  message(FATAL_ERROR "a failed run changed the previous report")
endif()
message(STATUS "stackpick-cell-sim: a full disk is exit ${rc} and the previous report is kept")
