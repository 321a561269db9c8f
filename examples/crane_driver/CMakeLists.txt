find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(crane_driver crane_driver.cpp)
target_link_libraries(crane_driver PRIVATE swayless_example_cli swayless_warnings nlohmann_json::nlohmann_json)

# Example tests: the default run must meet the issue's targets; errors exit 2.
find_program(SWAYLESS_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SWAYLESS_TEST_PYTHON)
  find_program(SWAYLESS_TEST_PYTHON NAMES python3)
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
