#pragma once
// Counts global operator new calls while armed (the replacement lives in
// alloc_counter.cpp, its own translation unit, so that no caller inlines it).
namespace swayless_test {
void arm_allocation_counter() noexcept;
long disarm_allocation_counter() noexcept;  // returns the count since arming
}  // namespace swayless_test
