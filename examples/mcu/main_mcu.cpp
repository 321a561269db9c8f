// examples/mcu: the bare-metal program. The rig's move of rig_maneuver.hpp in float on a
// Cortex-M4F (QEMU's mps2-an386), built with -fno-exceptions -fno-rtti: the shaper is made
// by RealTimeShaper::create() (no exception can be thrown), after which no allocation is
// allowed (malloc, calloc, realloc and free are wrapped by the linker, -Wl,--wrap, and
// counted). Every update() is timed with SysTick; under `qemu-system-arm -icount shift=0`
// the guest's clock advances 1 ns per executed instruction, so SysTick (25 MHz) ticks once
// every 40 instructions, a factor the program measures itself on a loop of known length.
// Prints the lines compare.cmake checks against the host's double run; exits non-zero if
// the library allocated after start-up or a move did not finish.
#include <malloc.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "rig_maneuver.hpp"

// ---- allocations, counted from the end of start-up --------------------------------------
namespace {
bool started = false;
std::size_t allocations_at_startup = 0, allocations_after_startup = 0, bytes_at_startup = 0;
void count(std::size_t bytes) {
  if (started)
    ++allocations_after_startup;
  else
    ++allocations_at_startup, bytes_at_startup += bytes;
}
}  // namespace

extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void __real_free(void*);
void* __wrap_malloc(std::size_t n) {
  count(n);
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  count(n * size);
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t n) {
  count(n);
  return __real_realloc(p, n);
}
void __wrap_free(void* p) {
  if (started && p) ++allocations_after_startup;
  __real_free(p);
}
}

// ---- the stack's peak: painted at reset, the untouched words counted at the end ----------
extern "C" {
extern std::uint32_t end, _estack;
constexpr std::uint32_t paint = 0x5A5AA5A5u;
constexpr std::size_t stack_reserve = 256 * 1024;  ///< the painted region below _estack
// Called by Reset_Handler before anything else uses the stack deeply.
void mcu_paint_stack() {
  std::uint32_t* sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &_estack - stack_reserve / 4; p < sp - 16; ++p) *p = paint;
}
}
static std::size_t stack_peak() {
  const std::uint32_t* p = &_estack - stack_reserve / 4;
  while (p < &_estack && *p == paint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<const char*>(&_estack) - reinterpret_cast<const char*>(p));
}

// ---- SysTick: a 24-bit down-counter at the processor clock --------------------------------
namespace {
volatile std::uint32_t& syst_csr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E010);
volatile std::uint32_t& syst_rvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E014);
volatile std::uint32_t& syst_cvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E018);
inline std::uint32_t ticks_between(std::uint32_t a, std::uint32_t b) { return (a - b) & 0xFFFFFFu; }

/// Instructions per SysTick tick, from a loop of 2·n + 3 instructions (subs + bne per turn).
double instructions_per_tick() {
  constexpr std::uint32_t n = 2000000;
  std::uint32_t k = n;
  const std::uint32_t a = syst_cvr;
  __asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(k)
      :
      : "cc");
  const std::uint32_t b = syst_cvr;
  return (2.0 * n + 3.0) / ticks_between(a, b);
}

struct Ticks {
  std::uint64_t sum = 0;
  std::uint32_t max = 0;
  std::size_t n = 0;
  void add(std::uint32_t t) {
    sum += t;
    if (t > max) max = t;
    ++n;
  }
};

void fatal(const char* where, const char* what) {
  std::printf("swayless fatal error: %s: %s\n", where, what);
  std::exit(3);
}

swayless::ShaperOrError<float> made;  // static storage: its size is in .bss
}  // namespace

extern "C" int mcu_main() {  // called by Reset_Handler (startup.cpp)
  syst_rvr = 0xFFFFFFu;
  syst_cvr = 0;
  syst_csr = 5;  // enable, processor clock, no interrupt
  const std::uint32_t program_start = syst_cvr;
  const double per_tick = instructions_per_tick();
  const std::uint32_t a0 = syst_cvr, b0 = syst_cvr;
  const std::uint32_t overhead = ticks_between(a0, b0);
  swayless::set_fatal_handler(fatal);

  // ---- start-up: the only allocations the library may make ----
  made = swayless::RealTimeShaper<float>::create(mcu_rig::config<float>());
  if (!made) {
    std::printf("create failed: %s\n", made.status.message.c_str());
    return 2;
  }
  // a rejected config reports the constructor's message without throwing
  swayless::ShaperConfig<float> bad = mcu_rig::config<float>();
  bad.v_max = -1.0f;
  const auto rejected = swayless::RealTimeShaper<float>::check_config(bad);
  swayless::LinearModePlant<float> plants[2] = {mcu_rig::plant<float>(), mcu_rig::plant<float>()};
  std::printf("mcu.check_config_bad_v_max %s\n", rejected.message.c_str());
  std::printf("mcu.startup_allocations %u\nmcu.startup_bytes %u\n", unsigned(allocations_at_startup),
              unsigned(bytes_at_startup));
  std::printf("mcu.sizeof_shaper %u\n", unsigned(sizeof(swayless::RealTimeShaper<float>)));
  std::printf("mcu.instructions_per_tick %.4f\nmcu.timer_read_overhead_ticks %u\n", per_tick, unsigned(overhead));
  started = true;

  bool ok = true;
  std::size_t allocations_in_moves = 0;
  for (int c = 0; c < 2; ++c) {
    Ticks identifying, lock, shaping;
    swayless::RealTimeShaper<float>& shaper = *made.shaper;
    const std::size_t before = allocations_after_startup;
    const auto r = mcu_rig::run(shaper, plants[c], float(mcu_rig::case_noise[c]), [&](auto update) {
      const swayless::ShaperPhase phase = shaper.phase();
      const std::uint32_t a = syst_cvr;
      const auto command = update();
      const std::uint32_t b = syst_cvr;
      const std::uint32_t t = ticks_between(a, b) - overhead;
      if (phase == swayless::ShaperPhase::identifying && command.phase != phase)
        lock.add(t);
      else if (phase == swayless::ShaperPhase::identifying)
        identifying.add(t);
      else
        shaping.add(t);
      return command;
    });
    allocations_in_moves += allocations_after_startup - before;
    mcu_rig::print("mcu_float", mcu_rig::case_name[c], r);
    const auto show = [&](const char* what, const Ticks& k) {
      std::printf("mcu.%s.instructions_%s_mean %.0f\nmcu.%s.instructions_%s_max %.0f\nmcu.%s.updates_%s %u\n",
                  mcu_rig::case_name[c], what, k.n ? double(k.sum) / double(k.n) * per_tick : 0.0,
                  mcu_rig::case_name[c], what, double(k.max) * per_tick, mcu_rig::case_name[c], what, unsigned(k.n));
    };
    show("identifying", identifying);
    show("lock", lock);
    show("shaping", shaping);
    ok = ok && r.phase == swayless::ShaperPhase::finished;
  }
  // from program_start to here (below 2^24 ticks: 671 M instructions), for a cross-check with
  // QEMU's own count (README.md)
  const std::uint32_t program_ticks = ticks_between(program_start, syst_cvr);
  const struct mallinfo heap = mallinfo();
  std::printf("mcu.program_instructions %.0f\n", double(program_ticks) * per_tick);
  std::printf("mcu.allocations_after_startup %u\n", unsigned(allocations_in_moves));
  std::printf("mcu.heap_arena_bytes %u\nmcu.heap_in_use_bytes %u\n", unsigned(heap.arena), unsigned(heap.uordblks));
  std::printf("mcu.stack_peak_bytes %u\n", unsigned(stack_peak()));
  std::printf("mcu.done %s\n", ok && allocations_in_moves == 0 ? "ok" : "FAILED");
  return ok && allocations_in_moves == 0 ? 0 : 1;
}
