# examples/stepper: shaper schedule → line protocol → serial port → stepper driver.
# POSIX only (termios); no hardware needed for the tests (pseudo-terminals).
if(NOT UNIX)
  message(STATUS "examples/stepper: not a POSIX system; skipping")
  return()
endif()
find_package(Catch2 2 QUIET)
find_package(Threads REQUIRED)

add_library(swayless_stepper STATIC serial_port.cpp)
target_include_directories(swayless_stepper PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(swayless_stepper PUBLIC swayless::swayless PRIVATE swayless_warnings)

if(NOT TARGET Catch2::Catch2)
  message(STATUS "examples/stepper: Catch2 v2 not found; skipping its tests")
  return()
endif()
if(NOT TARGET swayless_example_catch_main)
  add_library(swayless_example_catch_main OBJECT catch_main.cpp)
  target_link_libraries(swayless_example_catch_main PUBLIC Catch2::Catch2)
endif()

add_executable(example_stepper_protocol_tests test_protocol.cpp test_protocol_hardening.cpp)
target_link_libraries(example_stepper_protocol_tests PRIVATE swayless_stepper swayless_warnings
                      swayless_example_catch_main)
add_test(NAME example_stepper_protocol COMMAND example_stepper_protocol_tests)

add_executable(example_stepper_pty_tests test_serial_pty.cpp)
target_link_libraries(example_stepper_pty_tests PRIVATE swayless_stepper swayless_warnings
                      swayless_example_catch_main Threads::Threads)
add_test(NAME example_stepper_serial_pty COMMAND example_stepper_pty_tests)
set_tests_properties(example_stepper_serial_pty PROPERTIES TIMEOUT 30)
