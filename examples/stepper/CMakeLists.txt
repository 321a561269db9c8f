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

# ---- fuzzing: fuzz_swl1.cpp (parse_line + DeviceModel, invariants by abort()) ----------
# Always: fuzz_swl1_replay runs every file in fuzz_corpus/ (seeds and the regression
# inputs of fixed defects) through the target (ctest fuzz_regressions_fuzz_swl1),
# with UBSan when the compiler has it; SWAYLESS_FUZZERS=ON (clang): the libFuzzer
# binary fuzz_swl1 (scripts/fuzz). See cmake/SwaylessFuzz.cmake.
swayless_add_fuzzer(fuzz_swl1 fuzz_swl1.cpp INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/.. CORPUS fuzz_corpus)
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=undefined -fno-sanitize-recover=undefined")
set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=undefined)
check_cxx_source_compiles("int main() { return 0; }" SWAYLESS_STEPPER_HAVE_UBSAN)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(SWAYLESS_STEPPER_HAVE_UBSAN AND NOT SWAYLESS_FUZZERS)
  target_compile_options(fuzz_swl1_replay PRIVATE -fsanitize=undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_swl1_replay PRIVATE -fsanitize=undefined)
endif()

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

# ---- the drive's firmware: its C core on the host (StepperSim) and, with gcc-avr and
# libsimavr, the ATmega328P image under simavr (firmware/CMakeLists.txt) -------------------
add_subdirectory(firmware)
