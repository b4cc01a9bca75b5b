// Hard- and soft-iron estimation for one magnetometer: a streaming algebraic
// ellipsoid fit. Each sample adds the outer product of its quadric design
// vector to a fixed 10×10 scatter matrix (no heap, O(1) per sample); solving
// takes the scatter's eigenvector of smallest eigenvalue as the quadric
//     uᵀ A u + 2 lᵀ u + d = 0,
// checks that it is an ellipsoid, and returns the hard-iron offset b and the
// symmetric positive-definite W with |W (m - b)| = F on the ellipsoid.
// Planar data (a rotation about one axis) do not determine an ellipsoid; they
// fall back to the same fit restricted to the plane (see docs/calibration.md).
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace skewmag::calibration {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Scatter10 = Eigen::Matrix<double, 10, 10>;

// Sum over samples of D Dᵀ with D = [x², y², z², 2yz, 2xz, 2xy, 2x, 2y, 2z, 1]
// of u = m / scale. The scale is the norm of the first sample, which keeps
// every entry of D near 1 whatever the offsets, so the eigen-solution keeps
// its digits. The scatter also holds the raw first and second moments
// (D's linear and constant terms), which the quality figures use.
class EllipsoidScatter {
 public:
  void reset();
  // Ignores (returns false) a non-finite or zero vector, or one above
  // 10⁴ µT (the fusion's SKEWMAG_FIELD_LIMIT_UT).
  bool add(const Vec3& m_ut);

  std::uint64_t count() const { return count_; }
  double scale() const { return scale_; }
  const Scatter10& scatter() const { return scatter_; }
  // Mean and second moment E[m mᵀ] of the raw samples in µT (count() > 0).
  Vec3 mean_ut() const;
  Mat3 second_moment_ut() const;

 private:
  Scatter10 scatter_ = Scatter10::Zero();
  double scale_ = 0.0;
  std::uint64_t count_ = 0;
};

struct FitOptions {
  // Field magnitude the calibrated data are mapped onto, µT; 0 = the
  // ellipsoid's own size (F = geometric mean of its semi-axes, det W = 1).
  double field_ut = 0.0;
  std::uint64_t min_samples = 100;
  bool allow_planar = true;
  // Refuse a fit whose residual RMS exceeds this, µT; 0 = 5 % of F.
  double max_residual_rms_ut = 0.0;
};

enum class FitKind { None, Ellipsoid, Planar };

constexpr int kMessageSize = 192;

struct FitResult {
  bool ok = false;
  FitKind kind = FitKind::None;
  std::uint64_t samples = 0;
  Vec3 hard_iron_ut = Vec3::Zero();
  Mat3 soft_iron = Mat3::Identity();
  double field_ut = 0.0;         // the F the result maps onto
  double residual_rms_ut = 0.0;  // RMS of (|W(m-b)|² - F²)/(2F), ≈ |W(m-b)| - F
  // 3·λ_min of the covariance of the calibrated unit directions (2·λ_min of
  // the in-plane directions for a planar fit): 1 for an even cover of the
  // sphere (circle), 0 for a single direction.
  double coverage = 0.0;
  Vec3 direction_eigenvalues = Vec3::Zero();  // of that covariance, ascending
  // λ_max / λ_2 of the normalised scatter: how well the smallest eigenvector
  // (the quadric) is separated from the next; large = poorly determined.
  double condition = 0.0;
  // Predicted (first-order) standard errors of the result from the scatter:
  // of the offset, µT (RMS over the axes, summed), and of W, relative.
  double hard_iron_std_ut = 0.0;
  double soft_iron_rel_std = 0.0;
  Vec3 plane_normal = Vec3::Zero();  // planar fits: the rotation axis (sensor frame)
  char message[kMessageSize] = {0};
};

// Solves the fit for one sensor (index only used in messages). Never
// allocates. On refusal ok = false, hard/soft iron stay identity and the
// message says what is missing.
FitResult solve_ellipsoid(const EllipsoidScatter& scatter, const FitOptions& options, int sensor);

}  // namespace skewmag::calibration
