# examples/identify: crane_identify, offline identification of the swing mode
# from a CSV log (swayless::identify()), with --plot drawn by plot_identify.py.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The python that draws --plot: one that imports numpy and matplotlib (the first
# python3 on PATH may lack them; Debian's /usr/bin/python3 has them with
# python3-matplotlib). -DCRANE_IDENTIFY_PYTHON=... chooses one; empty: --plot exits 2.
set(CRANE_IDENTIFY_PYTHON "" CACHE FILEPATH "python3 with numpy and matplotlib for crane_identify --plot")
set(_crane_identify_python "${CRANE_IDENTIFY_PYTHON}")
if(NOT _crane_identify_python)
  find_program(_crane_identify_path_python NAMES python3)
  foreach(candidate ${Python_EXECUTABLE} /usr/bin/python3 ${_crane_identify_path_python})
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy, matplotlib" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(_crane_identify_python "${candidate}")
        break()
      endif()
    endif()
  endforeach()
endif()
if(_crane_identify_python)
  message(STATUS "crane_identify --plot: ${_crane_identify_python}")
else()
  message(STATUS "crane_identify --plot: no python3 with numpy and matplotlib found (--plot will exit 2)")
endif()

add_executable(crane_identify crane_identify.cpp)
target_link_libraries(crane_identify PRIVATE swayless_example_cli swayless_warnings nlohmann_json::nlohmann_json)
target_compile_definitions(crane_identify PRIVATE CRANE_IDENTIFY_PYTHON="${_crane_identify_python}"
                           CRANE_IDENTIFY_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_identify.py")
# the script ships next to the tool (found there first)
configure_file(plot_identify.py ${CMAKE_CURRENT_BINARY_DIR}/plot_identify.py COPYONLY)

# Tests (test_crane_identify.py, plain python3): logs from an independent RK4
# simulation of the driven mode; accuracy and honest wn_std over seeds, the log
# format and columns, bad input exits 2 naming it, --plot writes a PNG.
set(_crane_identify_test_python "${_crane_identify_python}")
if(NOT _crane_identify_test_python)
  find_program(_crane_identify_test_python NAMES python3)
endif()
foreach(part accuracy format errors plot)
  add_test(NAME example_crane_identify_${part}
    COMMAND ${_crane_identify_test_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_crane_identify.py
            $<TARGET_FILE:crane_identify> ${part} --plot-python "${_crane_identify_python}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(example_crane_identify_${part} PROPERTIES TIMEOUT 60)
endforeach()
