# ctest driver (issue 9): render a sequence with the independent renderer
# (aruco_render FLAGS: clean, --camera-like, --k1=...), replay it with
# aruco_replay --load DIR --window 0.35,0.6 --estimate-zeta --json (the lens
# distortion, if any, given to the tracker), and require the tracker's rms error
# ≤ 0.05 mm and |ω̂n/ωn − 1| ≤ TOL. EXTRA: more aruco_replay flags.
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
separate_arguments(_flags UNIX_COMMAND "${FLAGS}")
execute_process(COMMAND ${RENDER} --out ${DIR} --duration 0.7 ${_flags} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "aruco_render failed (${rc})")
endif()
set(_tracker_flags)
foreach(f ${_flags})
  if(f MATCHES "^--(k1|k2|p1|p2)=")
    list(APPEND _tracker_flags ${f})
  endif()
endforeach()
separate_arguments(_extra UNIX_COMMAND "${EXTRA}")
execute_process(COMMAND ${REPLAY} --load ${DIR} --window 0.35,0.6 --estimate-zeta ${_tracker_flags} ${_extra}
                        --expect-wn 4.273 --tolerance ${TOL} --max-rms-mm 0.05 --json
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "aruco_replay --load: outside the targets (exit ${rc}): ${out}${err}")
endif()
