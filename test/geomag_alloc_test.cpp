// skewmag_geomag_evaluate (and parsing COF text) never allocate: every
// malloc family call and operator new of this process is counted while they
// run. Under ASan/TSan the sanitizer owns malloc, so only operator new is
// counted there.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include "skewmag/geomag.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define GEOMAG_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GEOMAG_SANITIZED 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if !defined(GEOMAG_SANITIZED) && defined(__GLIBC__)
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t s) {
  note();
  return __libc_calloc(n, s);
}
void* realloc(void* p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
}
#define GEOMAG_COUNTS_MALLOC 1
static void* raw_malloc(size_t n) { return __libc_malloc(n); }
#else
static void* raw_malloc(size_t n) { return std::malloc(n); }
#endif

// Replacements of the global operators pair malloc with free by design.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  note();
  if (void* p = raw_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  note();
  if (void* p = raw_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

// A complete COF with made-up coefficients: parsing is what is measured.
std::string synthetic_cof() {
  std::string s = "2025.0 TEST-2025 01/01/2025\n";
  char line[96];
  for (int n = 1; n <= 12; ++n)
    for (int m = 0; m <= n; ++m) {
      std::snprintf(line, sizeof line, "%2d %2d %9.1f %9.1f %6.1f %6.1f\n", n, m, 30000.0 / (n * n * n),
                    m ? 500.0 / (n * m) : 0.0, 0.5 * n, m ? -0.1 * m : 0.0);
      s += line;
    }
  return s + "999999999999999999999999999999999999999999999999\n";
}

TEST(GeomagAlloc, CounterWorks) {
  g_allocations = 0;
  g_counting = true;
  void* p = std::malloc(16);
  int* q = new int(3);
  g_counting = false;
  std::free(p);
  delete q;
#ifdef GEOMAG_COUNTS_MALLOC
  EXPECT_EQ(g_allocations.load(), 2);
#else
  EXPECT_EQ(g_allocations.load(), 1);
#endif
}

TEST(GeomagAlloc, ParseAndEvaluateAllocateNothing) {
  const std::string text = synthetic_cof();
  alignas(std::max_align_t) static unsigned char memory[16384];
  size_t size = 0, align = 0;
  ASSERT_EQ(skewmag_geomag_model_size(&size, &align), SKEWMAG_OK);
  ASSERT_LE(size, sizeof memory);
  skewmag_geomag_model* model = nullptr;
  skewmag_geomag_error err;
  std::memset(&err, 0, sizeof err);
  err.struct_size = sizeof err;
  skewmag_geomag_field f;
  std::memset(&f, 0, sizeof f);
  f.struct_size = sizeof f;
  const std::string bad = text.substr(0, text.size() / 2);
  skewmag_fusion_config config;
  ASSERT_EQ(skewmag_fusion_config_default(&config), SKEWMAG_OK);

  int failures = 0;
  double sum = 0;
  g_allocations = 0;
  g_counting = true;
  if (skewmag_geomag_model_init_text(text.data(), text.size(), memory, size, &model, &err) != SKEWMAG_OK)
    ++failures;
  for (int i = 0; i <= 36 && model; ++i)
    for (int j = 0; j < 24; ++j) {
      const double lat = -90.0 + 5.0 * i, lon = -180.0 + 15.0 * j;
      if (skewmag_geomag_evaluate(model, lat, lon, 0.5 * j, 2025.0 + 0.1 * i, &f) != SKEWMAG_OK) ++failures;
      sum += f.total_nt + f.declination_deg_per_year;
    }
  if (model && skewmag_geomag_apply_declination(&f, &config) != SKEWMAG_OK) ++failures;
  double t = 0;
  if (skewmag_geomag_decimal_year(2027, 5, 17, &t) != SKEWMAG_OK) ++failures;
  // Errors allocate nothing either.
  if (model && skewmag_geomag_evaluate(model, 0, 0, 0, 2031.0, &f) != SKEWMAG_ERR_OUT_OF_DOMAIN) ++failures;
  skewmag_geomag_model* other = nullptr;
  if (skewmag_geomag_model_init_text(bad.data(), bad.size(), memory, size, &other, &err) != SKEWMAG_ERR_PARSE)
    ++failures;
  g_counting = false;

  EXPECT_EQ(failures, 0) << err.message;
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
