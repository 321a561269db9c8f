#pragma once
// Counts global operator new calls (every form: plain, nothrow, aligned, array)
// while armed. The replacements live in alloc_counter.cpp, their own translation
// unit, so that no caller inlines them; they use malloc/free throughout, so they
// are consistent under AddressSanitizer.
namespace swayless_test {
void arm_allocation_counter() noexcept;
long disarm_allocation_counter() noexcept;  // returns the count since arming
}  // namespace swayless_test
