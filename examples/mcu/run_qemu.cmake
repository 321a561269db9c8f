# examples/mcu: runs the bare-metal program under QEMU and checks it against the host.
#   cmake -DQEMU=qemu-system-arm -DELF=mcu_rig_Os.elf -DSIZE=arm-none-eabi-size
#         -DHOST=example_mcu_host_rig -DOUT=mcu_rig_Os.txt -P run_qemu.cmake
# -icount shift=0: the guest's clock advances 1 ns per instruction, which makes the
# SysTick timings of main_mcu.cpp instruction counts (and the run deterministic).
cmake_minimum_required(VERSION 3.16)
execute_process(COMMAND ${SIZE} -A ${ELF} COMMAND_ECHO STDOUT)
execute_process(COMMAND ${SIZE} ${ELF})
execute_process(
  COMMAND ${QEMU} -M mps2-an386 -nographic -monitor none -semihosting -icount shift=0 -kernel ${ELF}
  OUTPUT_FILE ${OUT}
  ERROR_VARIABLE qemu_errors
  RESULT_VARIABLE qemu_result
  TIMEOUT 60)
file(READ ${OUT} output)
message("${output}${qemu_errors}")
if(NOT qemu_result EQUAL 0)
  message(FATAL_ERROR "the bare-metal program under QEMU exited with ${qemu_result}")
endif()
execute_process(COMMAND ${HOST} --check ${OUT} RESULT_VARIABLE check_result)
if(NOT check_result EQUAL 0)
  message(FATAL_ERROR "the bare-metal run does not match the host's")
endif()
