// Pearson (Eq. 15) and the joint correlation (Eq. 14 and the n-sensor form)
// against hand-worked values.
#include <gtest/gtest.h>

#include <cmath>

#include "fusion/joint_correlation.hpp"

using namespace skewmag::fusion;

namespace {

TEST(Pearson, HandWorked) {
  // x = 1,2,3,4; y = 2,4,5,9: Sxy = 11, Sxx = 5, Syy = 26, r = 11/√130.
  EXPECT_NEAR(pearson(11.0, 5.0, 26.0, false), 11.0 / std::sqrt(130.0), 1e-15);
  EXPECT_NEAR(pearson(11.0, 5.0, 26.0, false), 0.9647638212377322, 1e-15);
  EXPECT_EQ(pearson(-5.0, 5.0, 5.0, false), -1.0);
  EXPECT_EQ(pearson(1.0, 5.0, 5.0, true), 0.0);   // flat: undefined, taken as 0
  EXPECT_EQ(pearson(0.0, 0.0, 5.0, false), 0.0);  // zero variance
  // Within a few ulps of ±1 snaps to it; further away does not.
  EXPECT_EQ(pearson(1.0 - 1e-15, 1.0, 1.0, false), 1.0);
  EXPECT_LT(pearson(1.0 - 1e-12, 1.0, 1.0, false), 1.0);
  EXPECT_EQ(pearson(5.0001, 5.0, 5.0, false), 1.0);  // rounding beyond 1 is clamped
}

TEST(JointCorrelation, TextbookHandWorked) {
  // r_ηa = 0.8, r_ηb = 0.6, r_ab = 0.5: (0.64 + 0.36 - 0.48) / 0.75 = 0.52/0.75.
  EXPECT_NEAR(joint_correlation_pair(0.8, 0.6, 0.5, 0.0, false), std::sqrt(0.52 / 0.75), 1e-15);
  EXPECT_NEAR(joint_correlation_pair(0.8, 0.6, 0.5, 0.0, false), 0.8326663997864531, 1e-15);
}

TEST(JointCorrelation, PrintedHandWorkedExceedsOne) {
  // The printed '+' form: (0.64 + 0.36 + 0.48) / 0.75 = 1.9733…, ρ > 1.
  const double rho = joint_correlation_pair(0.8, 0.6, 0.5, 0.0, true);
  EXPECT_NEAR(rho, std::sqrt(1.48 / 0.75), 1e-15);
  EXPECT_GT(rho, 1.0);
}

TEST(JointCorrelation, EpsilonInTheDenominator) {
  EXPECT_NEAR(joint_correlation_pair(0.8, 0.6, 0.5, 0.25, false), std::sqrt(0.52 / 1.0), 1e-15);
  // Perfectly correlated others: 0/ε, no division by zero.
  EXPECT_EQ(joint_correlation_pair(1.0, 1.0, 1.0, 1e-6, false), 0.0);
  EXPECT_NEAR(joint_correlation_pair(1.0, 1.0, 1.0, 1e-6, true), std::sqrt(4.0 / 1e-6), 1e-6);
}

TEST(JointCorrelation, RidgeReducesToThePairFormula) {
  // With ε = 0 the n-sensor form rᵀR⁻¹r equals Eq. 14 for two others.
  const double r[2] = {0.8, 0.6};
  const double R[2][2] = {{1.0, 0.5}, {0.5, 1.0}};
  EXPECT_NEAR((joint_correlation_ridge<double, 2>(r, R, 2, 0.0)), std::sqrt(0.52 / 0.75), 1e-14);
}

TEST(JointCorrelation, RidgeHandWorked) {
  // Uncorrelated others (R = I): ρ² = Σ r_i² = 0.75.
  const double r[3] = {0.5, 0.5, 0.5};
  const double R[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_NEAR((joint_correlation_ridge<double, 3>(r, R, 3, 0.0)), std::sqrt(0.75), 1e-15);
  // One other: ρ = |r| / √(1 + ε).
  const double r1[1] = {-0.7};
  const double R1[1][1] = {{1}};
  EXPECT_NEAR((joint_correlation_ridge<double, 1>(r1, R1, 1, 0.0)), 0.7, 1e-15);
  // Equicorrelated: R = (1-c)I + c·11ᵀ, r = s·1 gives ρ² = m s² / (1 + (m-1)c).
  const double c = 0.9, s = 0.95;
  const double re[3] = {s, s, s};
  const double Re[3][3] = {{1, c, c}, {c, 1, c}, {c, c, 1}};
  EXPECT_NEAR((joint_correlation_ridge<double, 3>(re, Re, 3, 0.0)), std::sqrt(3 * s * s / (1 + 2 * c)), 1e-14);
}

}  // namespace
