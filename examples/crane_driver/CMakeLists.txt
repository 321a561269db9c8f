find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(crane_driver crane_driver.cpp)
target_link_libraries(crane_driver PRIVATE swayless_example_cli swayless_warnings nlohmann_json::nlohmann_json)

# The whole chain (full_chain.hpp: rendered frames -> MarkerTracker -> shaper -> SWL1 over
# a pty -> the firmware's C core): needs OpenCV (aruco) and a POSIX pty; without them
# crane_driver has only --camera none --stepper none.
include(${CMAKE_CURRENT_SOURCE_DIR}/../aruco/cmake/swayless_opencv.cmake)
if(SWAYLESS_EXAMPLE_OPENCV_FOUND AND UNIX)
  enable_language(C)
  add_library(swayless_crane_driver_swl1 STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../stepper/firmware/swl1_device.c)
  set_target_properties(swayless_crane_driver_swl1 PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_include_directories(swayless_crane_driver_swl1 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(crane_driver PRIVATE swayless_example_opencv swayless_crane_driver_swl1)
  target_compile_definitions(crane_driver PRIVATE SWAYLESS_CRANE_DRIVER_FULL_CHAIN=1)
  set(SWAYLESS_CRANE_DRIVER_FULL_CHAIN ON)
else()
  message(STATUS "examples/crane_driver: OpenCV (aruco) or POSIX missing; crane_driver without --camera synthetic")
endif()

# Example tests: the default run must meet the issue's targets; errors exit 2.
find_program(SWAYLESS_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SWAYLESS_TEST_PYTHON)
  find_program(SWAYLESS_TEST_PYTHON NAMES python3)
endif()
# --plot draws its figures with plot_run.py (matplotlib) under this interpreter.
if(SWAYLESS_TEST_PYTHON)
  target_compile_definitions(crane_driver PRIVATE SWAYLESS_CRANE_DRIVER_PYTHON="${SWAYLESS_TEST_PYTHON}"
                             SWAYLESS_CRANE_DRIVER_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_run.py")
endif()
add_test(NAME example_crane_driver
  COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_crane_driver.py $<TARGET_FILE:crane_driver>)

# Issue 12's target table on the rig of sim/rig.hpp (rig_targets.py): the rows
# the full 20-seed run met must still meet the targets (5 seeds here; all 20 with
# SWAYLESS_TEST_FULL=1).
add_test(NAME example_crane_driver_rig_targets
  COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/rig_targets.py $<TARGET_FILE:crane_driver> --check --seeds 5)

# The reported wn_std on the shipped path (coverage_study.py): over 200 seeds per
# scenario the interval wn +- 1.96 wn_std must hold the truth at a rate consistent
# with 93-97 % (>= 90 % in the runs whose zeta was clamped to 0). 1000 seeds:
# `coverage_study.py CRANE_DRIVER` (docs/accuracy.md).
add_test(NAME example_crane_driver_coverage
  COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/coverage_study.py $<TARGET_FILE:crane_driver> --check --seeds 200)

# The whole rig in the loop (test_full_chain.py): scripts/demo's targets through rendered
# frames, the tracker, SWL1 over a pty and the firmware's core (5 seeds; 20 with
# SWAYLESS_TEST_FULL=1), 1 % corrupted serial bytes, the rig plants, --log, refusals.
if(SWAYLESS_CRANE_DRIVER_FULL_CHAIN)
  add_test(NAME example_crane_driver_full_chain
    COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_full_chain.py $<TARGET_FILE:crane_driver>)
  set_tests_properties(example_crane_driver_full_chain PROPERTIES TIMEOUT 900)
endif()
