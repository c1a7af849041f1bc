// The global operator new and delete replaced by ones that count, for the tests that check a
// call allocates nothing. Include it in exactly one source file of a test program (it defines
// the replacements), then turn test::counting on around the call and read what it counted.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// The replacements pair malloc with free throughout, but GCC (at -O1, in the sanitizer build)
// inlines them and then sees a free of what `new` returned: the warning is wrong here, for the
// whole test program that includes this.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace sortlast::test {

inline std::atomic<bool> counting{false};
inline std::atomic<long> allocations{0};
inline std::atomic<long long> allocated_bytes{0};

// Both forms of new allocate with malloc directly, so that every delete frees what malloc gave
// (GCC's -Wmismatched-new-delete, at -O1, sees through an operator new[] that calls operator new).
inline void* counted_malloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) {
    allocations.fetch_add(1, std::memory_order_relaxed);
    allocated_bytes.fetch_add(static_cast<long long>(n), std::memory_order_relaxed);
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

}  // namespace sortlast::test

void* operator new(std::size_t n) { return sortlast::test::counted_malloc(n); }
void* operator new[](std::size_t n) { return sortlast::test::counted_malloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
