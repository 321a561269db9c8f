# examples/mcu: the core on a Cortex-M4F. The rig's move (rig_maneuver.hpp) in float, built
# with arm-none-eabi-g++ -fno-exceptions -fno-rtti (Debian gcc-arm-none-eabi,
# libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib) for QEMU's mps2-an386 and run
# under qemu-system-arm (Debian qemu-system-arm); its switch times and final position are
# checked against the host's double run of the same source (host_rig --check). Without the
# cross compiler or QEMU the parts that need them are skipped; scripts/test installs both.

# The host side: the reference run, and the core compiled without exceptions on the host.
add_executable(example_mcu_host_rig host_rig.cpp)
target_link_libraries(example_mcu_host_rig PRIVATE swayless::swayless swayless_warnings)

add_executable(example_mcu_host_no_exceptions host_no_exceptions.cpp)
target_link_libraries(example_mcu_host_no_exceptions PRIVATE swayless::swayless swayless_warnings)
target_compile_options(example_mcu_host_no_exceptions PRIVATE -fno-exceptions -fno-rtti)
add_test(NAME example_mcu_host_no_exceptions COMMAND example_mcu_host_no_exceptions)
set_tests_properties(example_mcu_host_no_exceptions PROPERTIES PASS_REGULAR_EXPRESSION "no-exceptions build: ok")

find_program(SWAYLESS_ARM_CXX arm-none-eabi-g++)
find_program(SWAYLESS_ARM_SIZE arm-none-eabi-size)
find_program(SWAYLESS_QEMU_ARM qemu-system-arm)
set(_mcu_cpu -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb)
if(NOT SWAYLESS_ARM_CXX OR NOT SWAYLESS_ARM_SIZE)
  message(STATUS "examples/mcu: arm-none-eabi-g++ not found (apt-get install gcc-arm-none-eabi "
                 "libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib); no Cortex-M4F build")
  return()
endif()
# the C++ library and the semihosting specs for this CPU (separate Debian packages)
execute_process(COMMAND ${SWAYLESS_ARM_CXX} ${_mcu_cpu} -print-file-name=libstdc++.a OUTPUT_VARIABLE _mcu_libstdcxx
                OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${SWAYLESS_ARM_CXX} ${_mcu_cpu} -print-file-name=rdimon.specs OUTPUT_VARIABLE _mcu_rdimon
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT IS_ABSOLUTE "${_mcu_libstdcxx}" OR NOT IS_ABSOLUTE "${_mcu_rdimon}")
  message(STATUS "examples/mcu: arm-none-eabi's libstdc++ or newlib not found (apt-get install "
                 "libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib); no Cortex-M4F build")
  return()
endif()

get_target_property(_mcu_eigen Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(_mcu_includes -I${PROJECT_SOURCE_DIR}/include)
foreach(dir IN LISTS _mcu_eigen)
  list(APPEND _mcu_includes -isystem ${dir})
endforeach()
file(GLOB_RECURSE _mcu_core_headers ${PROJECT_SOURCE_DIR}/include/swayless/*.hpp)
set(_mcu_sources ${CMAKE_CURRENT_SOURCE_DIR}/main_mcu.cpp ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp)
# (-Wno-maybe-uninitialized: GCC 12's false positive on Eigen's SelfAdjointEigenSolver
# inlined into identify.hpp at -O2; -Wno-psabi: its note on a changed ABI of GCC 7.1.)
# -DNDEBUG as a release build (and the host's RelWithDebInfo): with asserts on, Eigen's
# assert strings (__PRETTY_FUNCTION__ of its templates) alone were 155 KB of .rodata.
# -Os (the size a controller ships) and -O2 (faster, larger)
foreach(opt Os O2)
  set(elf ${CMAKE_CURRENT_BINARY_DIR}/mcu_rig_${opt}.elf)
  add_custom_command(
    OUTPUT ${elf}
    COMMAND ${SWAYLESS_ARM_CXX} -std=c++17 ${_mcu_cpu} -fno-exceptions -fno-rtti -${opt} -DNDEBUG -ffunction-sections
            -fdata-sections -Wall -Wextra -Wpedantic -Wno-psabi -Wno-maybe-uninitialized
            $<$<BOOL:${SWAYLESS_WERROR}>:-Werror> ${_mcu_includes}
            ${_mcu_sources} -T ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld -nostartfiles -specs=rdimon.specs
            -Wl,--gc-sections -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free -o ${elf}
    COMMAND ${SWAYLESS_ARM_SIZE} ${elf}
    DEPENDS ${_mcu_sources} ${CMAKE_CURRENT_SOURCE_DIR}/rig_maneuver.hpp ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld
            ${_mcu_core_headers} ${PROJECT_SOURCE_DIR}/include/swayless/sim/plant.hpp
    COMMENT "arm-none-eabi-g++ -${opt}: the rig's move for the Cortex-M4F (mps2-an386)"
    COMMAND_EXPAND_LISTS VERBATIM)
  add_custom_target(mcu_rig_${opt} ALL DEPENDS ${elf})
  if(NOT SWAYLESS_QEMU_ARM)
    continue()
  endif()
  add_test(NAME example_mcu_qemu_${opt}
           COMMAND ${CMAKE_COMMAND} -DQEMU=${SWAYLESS_QEMU_ARM} -DELF=${elf} -DSIZE=${SWAYLESS_ARM_SIZE}
                   -DHOST=$<TARGET_FILE:example_mcu_host_rig> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/mcu_rig_${opt}.txt
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.cmake)
  set_tests_properties(example_mcu_qemu_${opt} PROPERTIES TIMEOUT 120)
endforeach()
if(NOT SWAYLESS_QEMU_ARM)
  message(STATUS "examples/mcu: qemu-system-arm not found (apt-get install qemu-system-arm); the image is not run")
endif()
