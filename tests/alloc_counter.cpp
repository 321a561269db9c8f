#include "alloc_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// Every replaceable global operator new/delete is replaced, not only the plain
// ones: a program that replaces some forms and not others pairs one
// implementation's new with another's delete (Catch2 allocates with
// new (std::nothrow); the library's default aligned forms would be freed by the
// replaced delete), which AddressSanitizer reports as alloc-dealloc-mismatch.
// Here all forms allocate with malloc / posix_memalign and release with free,
// and every allocation is counted while the counter is armed.

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_count{0};

void* try_alloc(std::size_t n, std::size_t alignment) noexcept {
  if (g_armed.load()) ++g_count;
  if (n == 0) n = 1;
  if (alignment <= alignof(std::max_align_t)) return std::malloc(n);
  void* p = nullptr;
  // posix_memalign, not aligned_alloc: it has no size-multiple-of-alignment rule
  return posix_memalign(&p, alignment, n) == 0 ? p : nullptr;
}

// The throwing forms: retry through the new-handler, as the standard ones do.
void* alloc_or_throw(std::size_t n, std::size_t alignment) {
  for (;;) {
    if (void* p = try_alloc(n, alignment)) return p;
    std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

std::size_t align(std::align_val_t a) noexcept { return static_cast<std::size_t>(a); }
}  // namespace

namespace swayless_test {
void arm_allocation_counter() noexcept {
  g_count = 0;
  g_armed = true;
}
long disarm_allocation_counter() noexcept {
  g_armed = false;
  return g_count.load();
}
}  // namespace swayless_test

// Allocation: plain, nothrow, aligned, aligned nothrow; single and array.
void* operator new(std::size_t n) { return alloc_or_throw(n, 0); }
void* operator new[](std::size_t n) { return alloc_or_throw(n, 0); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return try_alloc(n, 0); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return try_alloc(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return alloc_or_throw(n, align(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return alloc_or_throw(n, align(a)); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return try_alloc(n, align(a)); }
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return try_alloc(n, align(a));
}

// Deallocation: every form frees (malloc and posix_memalign memory alike).
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
