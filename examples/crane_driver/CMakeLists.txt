find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# One concept a file (crane_driver.cpp's file comment); serial.cpp only with serial ports.
add_executable(crane_driver crane_driver.cpp options.cpp checks.cpp plants.cpp simulated_run.cpp chain.cpp video.cpp
               replay.cpp report_json.cpp host_json.cpp output_files.cpp text_report.cpp)
target_link_libraries(crane_driver PRIVATE swayless_example_cli swayless_warnings nlohmann_json::nlohmann_json)
# Unity groups: the files that run the shaper each instantiate RealTimeShaper::update and the
# identification (about 45 s of CPU time a file at -O2), so they compile as one; the flags,
# checks and reports as another. SWAYLESS_UNITY_BUILD=OFF compiles every file on its own.
if(SWAYLESS_UNITY_BUILD AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.18)  # GROUP mode: 3.18
  set_target_properties(crane_driver PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(plants.cpp simulated_run.cpp chain.cpp video.cpp replay.cpp serial.cpp
                              PROPERTIES UNITY_GROUP crane_driver_modes)
  set_source_files_properties(crane_driver.cpp options.cpp checks.cpp report_json.cpp host_json.cpp output_files.cpp
                              text_report.cpp PROPERTIES UNITY_GROUP crane_driver_reports)
endif()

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
# --stepper /dev/ttyX: the host on a real serial port (stepper/serial_port.cpp, termios).
if(UNIX)
  target_sources(crane_driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../stepper/serial_port.cpp serial.cpp)
  target_compile_definitions(crane_driver PRIVATE SWAYLESS_CRANE_DRIVER_SERIAL=1)
  # A DeviceModel (stepper/protocol.hpp) on a pseudo-terminal in wall-clock time: the
  # drive the --stepper PATH test talks to.
  add_executable(swl1_pty_device swl1_pty_device.cpp)
  target_link_libraries(swl1_pty_device PRIVATE swayless::swayless swayless_warnings)
  target_include_directories(swl1_pty_device PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
endif()
# hardware.hpp (the travel limits, the lines of --dry-run): unit tests (Catch2 v2).
find_package(Catch2 2 QUIET)
if(TARGET Catch2::Catch2)
  if(NOT TARGET swayless_example_catch_main)
    add_library(swayless_example_catch_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/../aruco/catch_main.cpp)
    target_link_libraries(swayless_example_catch_main PUBLIC Catch2::Catch2)
  endif()
  add_executable(example_crane_driver_hardware_tests test_hardware.cpp)
  target_include_directories(example_crane_driver_hardware_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(example_crane_driver_hardware_tests PRIVATE swayless::swayless swayless_warnings
                        swayless_example_catch_main)
  add_test(NAME example_crane_driver_hardware_unit COMMAND example_crane_driver_hardware_tests)
endif()
# --camera realsense: the SDK (not in Debian); without it the mode is a clear refusal.
# With it (and OpenCV, a POSIX serial port) crane_driver links examples/realsense's adapter
# (the target swayless_realsense, defined there).
find_package(realsense2 QUIET)
if(realsense2_FOUND AND SWAYLESS_CRANE_DRIVER_FULL_CHAIN)
  target_compile_definitions(crane_driver PRIVATE SWAYLESS_CRANE_DRIVER_REALSENSE=1)
  target_link_libraries(crane_driver PRIVATE swayless_realsense)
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

# Any rig by default (default_targets.py): crane_driver with nothing but the move declared
# on the independent rig; every run completes on target, the medians meet the targets of
# docs/guide.md (3 seeds here; the table in the guide is its 20-seed run).
add_test(NAME example_crane_driver_default_targets
  COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/default_targets.py $<TARGET_FILE:crane_driver> --check
          --seeds 3)
set_tests_properties(example_crane_driver_default_targets PROPERTIES TIMEOUT 600)

# A drive that executes every command late, nobody told (latency_targets.py): a model of the
# real crane of tests/data/ais-hardware, latencies 0-80 ms over 20 seeds; no fault, on
# target, the medians of the issue "Real hardware" (docs/real_rigs.md).
add_test(NAME example_crane_driver_latency_targets
  COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/latency_targets.py $<TARGET_FILE:crane_driver> --check
          --seeds 20)
set_tests_properties(example_crane_driver_latency_targets PROPERTIES TIMEOUT 600)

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
  # the ramped drive alone (--drive-accel 800 and 2000, camera none: a few seconds): the
  # firmware executes the ramps, the schedule streamed through its 32-segment buffer
  add_test(NAME example_crane_driver_full_chain_ramped
    COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_full_chain.py $<TARGET_FILE:crane_driver> --ramped)
  set_tests_properties(example_crane_driver_full_chain_ramped PROPERTIES TIMEOUT 120)
  # --camera video:DIR (test_modes.py video): a sequence saved by aruco_replay --save and
  # one rendered by aruco_render, replayed open loop; the recorded-input errors (exit 2).
  add_test(NAME example_crane_driver_video
    COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_modes.py video $<TARGET_FILE:crane_driver>
            --replay $<TARGET_FILE:aruco_replay> --render $<TARGET_FILE:aruco_render>
            --dir ${CMAKE_CURRENT_BINARY_DIR}/video_sequences)
  set_tests_properties(example_crane_driver_video PROPERTIES TIMEOUT 300)
endif()
# The hardware modes (test_modes.py hardware): --dry-run, the travel limits, --camera
# realsense's refusal, and --stepper PATH against swl1_pty_device over a pseudo-terminal.
if(UNIX)
  add_test(NAME example_crane_driver_hardware
    COMMAND ${SWAYLESS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_modes.py hardware $<TARGET_FILE:crane_driver>
            --device $<TARGET_FILE:swl1_pty_device>)
  set_tests_properties(example_crane_driver_hardware PROPERTIES TIMEOUT 120)
endif()
