// skewmag_geomag_evaluate (and parsing COF text) never allocate: every
// heap call of this process is counted (test/malloc_counter.hpp) while they
// run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "malloc_counter.hpp"
#include "skewmag/geomag.h"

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
  malloc_counter::Scope heap;
  void* volatile p = std::malloc(16);
  int* volatile q = new int(3);
  heap.stop();
  std::free(p);
  delete q;
  EXPECT_EQ(heap.allocations(), 2);
  EXPECT_EQ(heap.frees(), 0);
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
  malloc_counter::Scope heap;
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
  heap.stop();

  EXPECT_EQ(failures, 0) << err.message;
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(heap.calls(), 0);
}

}  // namespace
