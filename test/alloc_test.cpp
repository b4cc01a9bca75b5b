// Allocation-free means proven: malloc, calloc, realloc, free and the C++
// allocation functions are interposed in this executable and counted while
// the library initialises into caller memory and fuses. (Not built under the
// sanitizers, which own malloc themselves.)
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "test_support.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_calls{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_calls.fetch_add(1, std::memory_order_relaxed);
}
using malloc_fn = void* (*)(size_t);
using calloc_fn = void* (*)(size_t, size_t);
using realloc_fn = void* (*)(void*, size_t);
using free_fn = void (*)(void*);
using aligned_fn = void* (*)(size_t, size_t);
}  // namespace

extern "C" {
extern void* __libc_malloc(size_t);
extern void* __libc_calloc(size_t, size_t);
extern void* __libc_realloc(void*, size_t);
extern void __libc_free(void*);
extern void* __libc_memalign(size_t, size_t);

void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) count();
  __libc_free(p);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
}

void* operator new(size_t n) {
  count();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  if (p) count();
  __libc_free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, size_t) noexcept { operator delete(p); }
void operator delete[](void* p, size_t) noexcept { operator delete(p); }

namespace {

using namespace testsupport;

struct Counting {
  Counting() {
    g_calls = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  long calls() const { return g_calls.load(); }
};

TEST(Alloc, InterpositionWorks) {
  // The guard itself: a test that cannot fail proves nothing.
  long seen;
  {
    Counting c;
    void* p = std::malloc(16);
    std::free(p);
    std::vector<int> v(10);
    seen = c.calls();
  }
  EXPECT_GE(seen, 3);
}

class AllocFree : public ::testing::TestWithParam<std::tuple<skewmag_method, skewmag_scalar, uint32_t, uint32_t>> {};

TEST_P(AllocFree, InitAndUpdatesNeverAllocate) {
  const auto [method, scalar, n, window] = GetParam();
  skewmag_fusion_config c = config(n, window, method, scalar);
  RandomStream stream(c, 17);
  std::vector<skewmag_sample_set> sets;
  for (int i = 0; i < 2000; ++i) sets.push_back(stream.next());
  std::vector<skewmag_output> outs(sets.size(), empty_output());
  size_t size = 0, align = 0;
  ASSERT_EQ(skewmag_fusion_size(&c, &size, &align), SKEWMAG_OK);
  std::vector<unsigned char> memory(size + align);
  unsigned char* base = memory.data();
  while (reinterpret_cast<uintptr_t>(base) % align) ++base;

  Counting counting;
  skewmag_fusion* f = nullptr;
  ASSERT_EQ(skewmag_fusion_init(&c, base, size, &f), SKEWMAG_OK);
  skewmag_calibration cal;
  skewmag_calibration_default(&cal);
  cal.hard_iron_ut[0] = 1;
  ASSERT_EQ(skewmag_fusion_set_calibration(f, 0, &cal), SKEWMAG_OK);
  for (size_t i = 0; i < sets.size() / 2; ++i) ASSERT_EQ(skewmag_fusion_update(f, &sets[i], &outs[i]), SKEWMAG_OK);
  ASSERT_EQ(skewmag_fusion_update(f, &sets[0], nullptr), SKEWMAG_OK);
  ASSERT_EQ(skewmag_fusion_update_batch(f, &sets[1000], 1000, &outs[1000], nullptr), SKEWMAG_OK);
  skewmag_output last = empty_output();
  ASSERT_EQ(skewmag_fusion_last_output(f, &last), SKEWMAG_OK);
  ASSERT_EQ(skewmag_fusion_reset(f), SKEWMAG_OK);
  skewmag_fusion_config got;
  got.struct_size = sizeof got;
  ASSERT_EQ(skewmag_fusion_get_config(f, &got), SKEWMAG_OK);
  // Errors too must not allocate.
  skewmag_sample_set bad = sets[0];
  bad.t = NAN;
  ASSERT_EQ(skewmag_fusion_update(f, &bad, nullptr), SKEWMAG_ERR_NOT_FINITE);
  EXPECT_EQ(counting.calls(), 0);
}

INSTANTIATE_TEST_SUITE_P(
    Engines, AllocFree,
    ::testing::Combine(::testing::Values(SKEWMAG_METHOD_RAW, SKEWMAG_METHOD_KALMAN, SKEWMAG_METHOD_CORRELATION),
                       ::testing::Values(SKEWMAG_SCALAR_DOUBLE, SKEWMAG_SCALAR_FLOAT),
                       ::testing::Values(2u, 3u, 8u), ::testing::Values(3u, 50u, 256u)));

TEST(Alloc, CreateAllocatesExactlyOnce) {
  skewmag_fusion_config c = config(3, 50, SKEWMAG_METHOD_CORRELATION);
  long calls;
  {
    Counting counting;
    skewmag_fusion* f = nullptr;
    ASSERT_EQ(skewmag_fusion_create(&c, &f), SKEWMAG_OK);
    skewmag_fusion_destroy(f);
    calls = counting.calls();
  }
  EXPECT_EQ(calls, 2);  // one aligned_alloc, one free
}

}  // namespace
