// The streaming fit is allocation-free: init into caller memory, adding
// samples, solving, reading results and applying them to a fusion make no
// heap call. malloc & co. and operator new are interposed in this
// executable and counted. Under a sanitizer (which owns malloc) the check
// is skipped.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "calibration_sim_fixture.hpp"
#include "skewmag/calibration.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SKEWMAG_CALIB_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SKEWMAG_CALIB_SANITIZED 1
#endif
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_calls{0};
[[maybe_unused]] void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#ifndef SKEWMAG_CALIB_SANITIZED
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
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
}

void* operator new(size_t n) {
  count();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) {
  count();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  if (p) count();
  __libc_free(p);
}
void operator delete[](void* p) noexcept {
  if (p) count();
  __libc_free(p);
}
void operator delete(void* p, size_t) noexcept {
  if (p) count();
  __libc_free(p);
}
void operator delete[](void* p, size_t) noexcept {
  if (p) count();
  __libc_free(p);
}
#endif

TEST(CalibrationAlloc, StreamingFitNeverTouchesTheHeap) {
#ifdef SKEWMAG_CALIB_SANITIZED
  GTEST_SKIP() << "malloc belongs to the sanitizer in this build";
#else
  // Everything that may allocate happens before counting starts.
  for (const skewmag_alignment_mode mode : {SKEWMAG_ALIGNMENT_MEAN_OF_OTHERS, SKEWMAG_ALIGNMENT_REFERENCE}) {
    skewmag_calibration_fit_config c;
    skewmag_calibration_fit_config_default(&c);
    c.alignment = mode;
    c.field_ut = calibsim::kFieldUt;
    size_t size = 0, align = 0;
    ASSERT_EQ(skewmag_calibration_fit_size(&c, &size, &align), SKEWMAG_OK);
    std::vector<unsigned char> block(size + align);
    void* mem = block.data();
    while (reinterpret_cast<uintptr_t>(mem) % align) mem = static_cast<unsigned char*>(mem) + 1;
    calibsim::Log log(3, SKEWMAG_MOUNTING_PAPER, 9);
    std::vector<skewmag_sample_set> sets;
    std::vector<calibsim::Vec3> refs;
    for (int i = 0; i < 1500; ++i) {
      calibsim::Vec3 bp;
      sets.push_back(log.next(i < 1000 ? calibsim::Motion::Tumble : calibsim::Motion::Level, &bp));
      refs.push_back(bp);
    }
    skewmag_fusion_config fc;
    skewmag_fusion_config_default(&fc);
    skewmag_fusion* fusion = nullptr;
    ASSERT_EQ(skewmag_fusion_create(&fc, &fusion), SKEWMAG_OK);
    skewmag_calibration_fit_result r{};
    r.struct_size = sizeof r;

    g_calls = 0;
    g_counting = true;
    skewmag_calibration_fit* fit = nullptr;
    const skewmag_status init = skewmag_calibration_fit_init(&c, mem, size, &fit);
    skewmag_status added = SKEWMAG_OK;
    for (std::size_t i = 0; i < sets.size() && added == SKEWMAG_OK; ++i) {
      const double ref[3] = {refs[i].x(), refs[i].y(), refs[i].z()};
      added = skewmag_calibration_fit_add_set(fit, &sets[i], ref);
      if (added == SKEWMAG_OK && i % 7 == 0) added = skewmag_calibration_fit_add(fit, 1, sets[i].field_ut[1]);
    }
    const skewmag_status solved = skewmag_calibration_fit_solve(fit);
    const skewmag_status got = skewmag_calibration_fit_get_result(fit, 2, &r);
    const skewmag_status applied = skewmag_calibration_fit_apply(fit, fusion);
    const char* message = skewmag_calibration_fit_message(fit);
    g_counting = false;

    EXPECT_EQ(g_calls.load(), 0) << "heap calls during the streaming fit";
    EXPECT_EQ(init, SKEWMAG_OK);
    EXPECT_EQ(added, SKEWMAG_OK);
    EXPECT_EQ(solved, SKEWMAG_OK) << message;
    EXPECT_EQ(got, SKEWMAG_OK);
    EXPECT_EQ(applied, SKEWMAG_OK);
    skewmag_fusion_destroy(fusion);
  }
  // The counter does count (the test can fail).
  g_calls = 0;
  g_counting = true;
  void* volatile p = std::malloc(16);
  std::free(p);
  g_counting = false;
  EXPECT_EQ(g_calls.load(), 2);
#endif
}
