# cmake -DELF=… -DAVR_SIZE=… -P check_size.cmake: prints the image's size and fails if it
# does not fit an Arduino Nano (ATmega328P: 32 256 bytes of flash after the bootloader,
# 2048 bytes of RAM with at least 512 left to the stack).
execute_process(COMMAND ${AVR_SIZE} -A ${ELF} OUTPUT_VARIABLE sections RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-size failed on ${ELF}")
endif()
set(text 0)
set(data 0)
set(bss 0)
foreach(s text data bss)
  if(sections MATCHES "\\.${s}[ \t]+([0-9]+)")
    set(${s} ${CMAKE_MATCH_1})
  endif()
endforeach()
math(EXPR flash "${text} + ${data}")
math(EXPR ram "${data} + ${bss}")
message(STATUS "swl1_firmware.elf: flash ${flash} bytes (.text ${text} + .data ${data}) of 32256, "
               "RAM ${ram} bytes (.data ${data} + .bss ${bss}) of 2048")
if(flash GREATER 32256 OR ram GREATER 1536)
  message(FATAL_ERROR "swl1_firmware.elf does not fit an ATmega328P with its bootloader and a 512-byte stack")
endif()
