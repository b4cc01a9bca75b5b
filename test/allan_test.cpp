// Allan deviation and its three-term fit on simulated static logs whose
// noise parameters are known.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/allan.hpp"
#include "sim/rng.hpp"
#include "sim/sensor_model.hpp"

using namespace skewmag::sim;

namespace {
MagErrorParams only(double white, double bi, double rw) {
  MagErrorParams p;
  p.bias_rc_sigma_ut = 0;
  p.gm_sigma_ut = 0;
  p.scale_sigma = 0;
  p.misalignment_sigma_deg = 0;
  p.asa_min = p.asa_max = 128;
  p.quantise = false;
  p.white_sigma_ut = white;
  p.bias_instability_ut = bi;
  p.rw_ut_per_sqrt_s = rw;
  return p;
}

std::vector<double> static_log(const MagErrorParams& p, std::uint64_t seed, std::size_t n, int axis) {
  Ak8963Model m(p, seed, 0);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = m.measure(Vec3(20, 1, 44), i ? 0.01 : 0.0).field_ut[axis];
  return x;
}
}  // namespace

TEST(Allan, WhiteNoiseFallsAsInverseRootTau) {
  Rng r(3);
  std::vector<double> x(100000);
  for (double& v : x) v = 0.5 * r.normal();
  const auto c = allan_deviation(x.data(), x.size(), 0.01);
  ASSERT_GT(c.size(), 30u);
  EXPECT_DOUBLE_EQ(c.front().tau_s, 0.01);
  // σ(τ) = σ_sample·√(dt/τ) for white noise.
  for (const AllanPoint& p : c) {
    if (p.independent > 100) {
      EXPECT_NEAR(p.adev / (0.5 * std::sqrt(0.01 / p.tau_s)), 1.0, 0.12) << p.tau_s;
    }
  }
  const AllanFit f = fit_allan(c);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.white_noise, 0.05, 0.003);  // 0.5 per sample at 100 Hz = 0.05/√Hz
  EXPECT_LT(f.random_walk, 0.002);
}

TEST(Allan, RandomWalkRisesAsRootTau) {
  Rng r(4);
  std::vector<double> x(200000);
  double b = 0;
  for (double& v : x) {
    b += 0.02 * std::sqrt(0.01) * r.normal();
    v = b;
  }
  const AllanFit f = fit_allan(allan_deviation(x.data(), x.size(), 0.01));
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.random_walk, 0.02, 0.006);
}

TEST(Allan, RecoversTheSimulatorsThreeTerms) {
  // N = 0.3 µT per sample at 100 Hz → 0.03 µT/√Hz; B = 0.1 µT; K = 0.02 µT/√s,
  // 4000 s logs. The random walk shows only in the last decade of τ, where
  // few independent clusters remain: its estimate is good to about ±50 %.
  const MagErrorParams p = only(0.3, 0.1, 0.02);
  for (std::uint64_t seed : {1u, 2u}) {
    const auto x = static_log(p, seed, 400000, seed == 1 ? 1 : 2);
    const auto curve = allan_deviation(x.data(), x.size(), 0.01);
    const AllanFit f = fit_allan(curve);
    ASSERT_TRUE(f.valid);
    EXPECT_NEAR(f.white_noise, 0.03, 0.0045) << seed;
    EXPECT_NEAR(f.bias_instability, 0.1, 0.025) << seed;
    EXPECT_NEAR(f.random_walk, 0.02, 0.01) << seed;
    EXPECT_NEAR(f.min_adev, 0.664 * 0.1, 0.012) << seed;
  }
}

TEST(Allan, DegenerateInputs) {
  const double x[4] = {1, 2, 3, 4};
  EXPECT_TRUE(allan_deviation(x, 4, 0.01).empty());
  EXPECT_TRUE(allan_deviation(nullptr, 100, 0.01).empty());
  EXPECT_FALSE(fit_allan({}).valid);
  std::vector<double> flat(1000, 0.0);
  EXPECT_FALSE(fit_allan(allan_deviation(flat.data(), flat.size(), 0.01)).valid);  // σ = 0 everywhere
}
