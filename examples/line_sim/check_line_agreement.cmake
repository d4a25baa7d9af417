# Runs stackpick-line-sim --fidelity both into OUT (a calibration, the full-fidelity line,
# the timed line fitted to a full-fidelity line on another window) and checks that the
# stacks packed by the two on the common window agree within 2 %.
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${EXE} --out ${OUT} --fidelity both --physics-verdict off --arms 3 --speed 0.024
                        --duration 900
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "stackpick-line-sim exited with ${rc}\n${err}")
endif()
file(READ ${OUT}/report.json json)
string(JSON diff GET "${json}" agreement relative_difference)
string(JSON full GET "${json}" agreement packed_full)
string(JSON timed GET "${json}" agreement packed_timed)
string(JSON supplied GET "${json}" agreement supplied)
if(supplied LESS 100 OR full LESS 50)
  message(FATAL_ERROR "too few stacks to compare: ${full} of ${supplied} packed at full fidelity")
endif()
if(diff GREATER 0.02)
  message(FATAL_ERROR "full fidelity packed ${full}, timed ${timed} of ${supplied}: they differ by ${diff} (> 2 %)")
endif()
message(STATUS "agreement: full ${full}, timed ${timed} of ${supplied} packed (relative difference ${diff})")
