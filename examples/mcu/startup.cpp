// examples/mcu: reset handler and vector table for the Cortex-M4F of QEMU's mps2-an386.
// Copies .data, zeroes .bss, enables the FPU, runs the static constructors and mcu_main(),
// and exits through semihosting (newlib's librdimon: printf goes to QEMU's console). Linked
// with -nostartfiles: what the C runtime's start files would define is defined here.
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
void initialise_monitor_handles();
int mcu_main();
void* __dso_handle = nullptr;  // static destructors register with it (__cxa_atexit)
void _init() {}
void _fini() {}
void Reset_Handler();
void Default_Handler();
void mcu_paint_stack();
}

extern "C" void Default_Handler() {
  for (;;) {
  }
}

extern "C" void Reset_Handler() {
  std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // CP10 and CP11 full access (CPACR), before any floating-point instruction
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88) |= (0xFu << 20);
  __asm volatile("dsb\n isb");
  mcu_paint_stack();
  initialise_monitor_handles();
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  std::exit(mcu_main());
}

using Handler = void (*)();
// initial stack pointer, reset, NMI, HardFault, MemManage, BusFault, UsageFault
__attribute__((section(".isr_vector"), used)) const Handler vector_table[16] = {reinterpret_cast<Handler>(&_estack),
                                                                                Reset_Handler,
                                                                                Default_Handler,
                                                                                Default_Handler,
                                                                                Default_Handler,
                                                                                Default_Handler,
                                                                                Default_Handler,
                                                                                nullptr,
                                                                                nullptr,
                                                                                nullptr,
                                                                                nullptr,
                                                                                Default_Handler,
                                                                                Default_Handler,
                                                                                nullptr,
                                                                                Default_Handler,
                                                                                Default_Handler};
