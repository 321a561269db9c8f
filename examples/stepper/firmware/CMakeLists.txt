# examples/stepper/firmware: the drive's C core (swl1_device.c) on the host (StepperSim, its
# tests against DeviceModel) and, when avr-gcc and libsimavr are installed (Debian gcc-avr,
# avr-libc, simavr, libsimavr-dev; scripts/test installs them), the ATmega328P image and its
# tests under simavr. Included from examples/stepper/CMakeLists.txt after Catch2 was found.
enable_language(C)

add_library(swayless_swl1_core STATIC swl1_device.c)
target_include_directories(swayless_swl1_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set_target_properties(swayless_swl1_core PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(swayless_swl1_core PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${SWAYLESS_WERROR}>:-Werror>)

add_executable(example_stepper_firmware_core_tests test_firmware_core.cpp)
target_link_libraries(example_stepper_firmware_core_tests PRIVATE swayless_swl1_core swayless_stepper swayless_warnings
                      swayless_example_catch_main)
target_compile_definitions(example_stepper_firmware_core_tests
                           PRIVATE SWL1_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/../fuzz_corpus")
add_test(NAME example_stepper_firmware_core COMMAND example_stepper_firmware_core_tests)
set_tests_properties(example_stepper_firmware_core PROPERTIES TIMEOUT 60)

# ---- the ATmega328P image (avr-gcc) and the simavr harness ---------------------------------
find_program(SWAYLESS_AVR_GCC avr-gcc)
find_program(SWAYLESS_AVR_SIZE avr-size)
find_path(SWAYLESS_SIMAVR_INCLUDE sim_avr.h PATH_SUFFIXES simavr)
find_library(SWAYLESS_SIMAVR_LIBRARY simavr)
if(NOT SWAYLESS_AVR_GCC OR NOT SWAYLESS_AVR_SIZE)
  message(STATUS "examples/stepper/firmware: avr-gcc not found (apt-get install gcc-avr avr-libc); no firmware image")
  return()
endif()
set(SWL1_ELF ${CMAKE_CURRENT_BINARY_DIR}/swl1_firmware.elf)
add_custom_command(
  OUTPUT ${SWL1_ELF}
  COMMAND ${SWAYLESS_AVR_GCC} -mmcu=atmega328p -DF_CPU=16000000UL -Os -std=c99 -Wall -Wextra -Wpedantic -Werror
          -ffunction-sections -fdata-sections -Wl,--gc-sections ${CMAKE_CURRENT_SOURCE_DIR}/main_avr.c
          ${CMAKE_CURRENT_SOURCE_DIR}/swl1_device.c -o ${SWL1_ELF}
  COMMAND ${SWAYLESS_AVR_SIZE} -C --mcu=atmega328p ${SWL1_ELF}
  DEPENDS main_avr.c swl1_device.c swl1_device.h
  COMMENT "avr-gcc: the SWL1 firmware for the ATmega328P"
  VERBATIM)
add_custom_target(swl1_firmware ALL DEPENDS ${SWL1_ELF})
# the image must fit a Nano (32 KiB flash less the 512-byte bootloader; 2 KiB RAM, of which
# at least 512 bytes are left to the stack)
add_test(NAME example_stepper_firmware_size
         COMMAND ${CMAKE_COMMAND} -DELF=${SWL1_ELF} -DAVR_SIZE=${SWAYLESS_AVR_SIZE} -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_size.cmake)

if(NOT SWAYLESS_SIMAVR_INCLUDE OR NOT SWAYLESS_SIMAVR_LIBRARY)
  message(STATUS "examples/stepper/firmware: libsimavr not found (apt-get install simavr libsimavr-dev); "
                 "the image is not run")
  return()
endif()
add_executable(example_stepper_firmware_simavr_tests test_firmware_simavr.cpp)
add_dependencies(example_stepper_firmware_simavr_tests swl1_firmware)
target_include_directories(example_stepper_firmware_simavr_tests SYSTEM PRIVATE ${SWAYLESS_SIMAVR_INCLUDE})
target_link_libraries(example_stepper_firmware_simavr_tests PRIVATE swayless_swl1_core swayless_stepper
                      swayless_warnings swayless_example_catch_main ${SWAYLESS_SIMAVR_LIBRARY})
target_compile_definitions(example_stepper_firmware_simavr_tests PRIVATE SWL1_FIRMWARE_ELF="${SWL1_ELF}")
# one ctest per case: each runs seconds of simulated 16 MHz time
foreach(part rig watchdog corrupt stream underrun)
  add_test(NAME example_stepper_firmware_simavr_${part} COMMAND example_stepper_firmware_simavr_tests "[${part}]")
  set_tests_properties(example_stepper_firmware_simavr_${part} PROPERTIES TIMEOUT 120)
endforeach()
