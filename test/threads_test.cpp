// Distinct handles are independent: several threads each drive their own
// fusion at once (run under ThreadSanitizer by the tsan preset), and every
// thread's results equal a single-threaded run of the same stream.
#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

#include "test_support.hpp"

using namespace testsupport;

namespace {

std::vector<skewmag_output> run(const skewmag_fusion_config& c, uint64_t seed, int samples) {
  skewmag_fusion* f = nullptr;
  EXPECT_EQ(skewmag_fusion_create(&c, &f), SKEWMAG_OK);
  RandomStream stream(c, seed);
  std::vector<skewmag_output> outs;
  for (int i = 0; i < samples; ++i) {
    skewmag_sample_set s = stream.next();
    skewmag_output o = empty_output();
    EXPECT_EQ(skewmag_fusion_update(f, &s, &o), SKEWMAG_OK);
    outs.push_back(o);
  }
  skewmag_fusion_destroy(f);
  return outs;
}

TEST(Threads, DistinctHandlesInParallel) {
  constexpr int kThreads = 4, kSamples = 3000;
  std::vector<skewmag_fusion_config> configs;
  for (int t = 0; t < kThreads; ++t)
    configs.push_back(config(t % 2 ? 3 : 8, 10 + 20 * t,
                             t == 3 ? SKEWMAG_METHOD_KALMAN : SKEWMAG_METHOD_CORRELATION,
                             t == 2 ? SKEWMAG_SCALAR_FLOAT : SKEWMAG_SCALAR_DOUBLE));
  std::vector<std::vector<skewmag_output>> parallel(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] { parallel[t] = run(configs[t], 100 + t, kSamples); });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    const auto serial = run(configs[t], 100 + t, kSamples);
    ASSERT_EQ(serial.size(), parallel[t].size());
    for (size_t i = 0; i < serial.size(); ++i)
      ASSERT_EQ(std::memcmp(&serial[i], &parallel[t][i], sizeof serial[i]), 0) << t << " " << i;
  }
}

TEST(Threads, SharedReadOnlyFunctions) {
  std::vector<std::thread> threads;
  std::vector<int> ok(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&ok, t] {
      for (int i = 0; i < 2000; ++i) {
        double r[3][9];
        ok[t] += skewmag_mounting_preset_rotations(SKEWMAG_MOUNTING_PAPER, 3, r) == SKEWMAG_OK;
        ok[t] += skewmag_get_api(1) != nullptr;
        ok[t] += skewmag_strerror(SKEWMAG_ERR_NULL)[0] == 'a';
      }
    });
  for (auto& th : threads) th.join();
  for (int v : ok) EXPECT_EQ(v, 6000);
}

}  // namespace
