#pragma once

// Test support: counts heap allocations of the whole test executable, to check that a steady-state call
// allocates nothing. Replaces the global operator new/delete: include it from exactly one file of a test
// executable (each unit test is one file).

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace interaction_lane_grid {
namespace test_support {
inline std::atomic<std::size_t> g_allocations{0};
}  // namespace test_support
}  // namespace interaction_lane_grid

// Not inlined: the compiler would otherwise see free() on memory from operator new and warn about a mismatch.
[[gnu::noinline]] void* operator new(std::size_t n) {
  ++interaction_lane_grid::test_support::g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
