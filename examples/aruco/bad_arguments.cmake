# ctest example_aruco_bad_arguments: every bad command line below must make
# aruco_render or aruco_replay exit with status 2 and a message on stderr that
# names the option and the value.
# cmake -DRENDER=<aruco_render> -DREPLAY=<aruco_replay> -DWORK_DIR=<dir> -P bad_arguments.cmake
#
# Each case is "TOOL|ARGS|REGEX" (TOOL render or replay; ARGS separated by spaces).
file(MAKE_DIRECTORY ${WORK_DIR})
set(cases
  "render|--exposure-ms 5|--exposure-ms must be in .0, 3.333333333. ms .below the frame period at --rate 300., got 5"
  "render|--exposure-ms -1|--exposure-ms must be in .0, 3.333333333. ms.*got -1"
  "render|--rate 100 --exposure-ms 10|--exposure-ms must be in .0, 10. ms .below the frame period at --rate 100., got 10"
  "render|--exposure-ms 1 --exposure-samples 0|--exposure-samples must be in .1, 200., got 0"
  "render|--exposure-samples 201|--exposure-samples must be in .1, 200., got 201"
  "render|--pre-roll -0.5|--pre-roll must be in .0, 60. s, got -0.5"
  "render|--pre-roll 61|--pre-roll must be in .0, 60. s, got 61"
  "render|--tilt-per-mm nan|--tilt-per-mm.*nan"
  "render|--exposure-ms abc|--exposure-ms.*abc"
  "replay|--track-csv ${WORK_DIR}/no/such/dir/track.csv|cannot write --track-csv '${WORK_DIR}/no/such/dir/track.csv'")
set(failed 0)
foreach(case IN LISTS cases)
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 tool)
  list(GET parts 1 shown)
  list(GET parts 2 regex)
  separate_arguments(args UNIX_COMMAND "${shown}")
  if(tool STREQUAL "render")
    set(cmd ${RENDER} --out ${WORK_DIR} --duration 0.01 ${args})
  else()
    set(cmd ${REPLAY} --window 0.05,0.1 ${args})
  endif()
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    message(SEVERE_WARNING "aruco_${tool} ${shown}: exit status ${rc}, expected 2\n${err}")
    set(failed 1)
  elseif(NOT err MATCHES "${regex}")
    message(SEVERE_WARNING "aruco_${tool} ${shown}: stderr does not match '${regex}':\n${err}")
    set(failed 1)
  else()
    message(STATUS "aruco_${tool} ${shown}: exit 2, ${err}")
  endif()
endforeach()
if(failed)
  message(FATAL_ERROR "some bad command lines were not refused as expected")
endif()
