#include "fusion/detector.hpp"

#include <cmath>

#include "skewmag/skewmag.h"

namespace skewmag::fusion {

namespace {
constexpr double kRadToDeg = 57.295779513082320876798;

// The correlation evidence needs a window in which the field direction
// moved: on a still platform ρ correlates noise with noise and is
// meaningless (the paper's weights are then arbitrary, not wrong). The gate:
// the fused direction's variance over about a window (std >= kMotionMinStd,
// ≈ 2° of rotation; the normalised noise of one sensor is ≈ 0.006) and over
// the last quarter window (std >= kMotionMinStd/4), so that it closes soon
// after the platform stops instead of when the long average forgets.
constexpr double kMotionMinStd = 0.03;

double ema(double prev, double x, double alpha) { return prev + alpha * (x - prev); }
double finite_or_zero(double v) { return std::isfinite(v) ? v : 0.0; }
}  // namespace

void Detector::init(const Settings& s) {
  enabled_ = s.detection;
  has_reference_ = s.reference_field_ut > 0.0;
  positions_known_ = s.positions_known;
  correlation_ = s.method == Method::Correlation || s.method == Method::Dipole;
  sensors_ = s.sensors;
  reference_ut_ = s.reference_field_ut;
  inclination_deg_ = s.reference_inclination_deg;
  inv_tol_[SKEWMAG_EVIDENCE_NORM] = 1.0 / s.norm_tolerance_ut;
  inv_tol_[SKEWMAG_EVIDENCE_DIP] = 1.0 / s.dip_tolerance_deg;
  inv_tol_[SKEWMAG_EVIDENCE_GRADIENT] = 1.0 / s.gradient_tolerance_ut;
  inv_tol_[SKEWMAG_EVIDENCE_CORRELATION] = 1.0 / s.correlation_tolerance;
  threshold_ = s.detect_threshold;
  alpha_ = 1.0 / static_cast<double>(s.detect_smoothing);
  alpha_corr_ = 1.0 / static_cast<double>(s.window);
  alpha_recent_ = s.window >= 4 ? 4.0 / static_cast<double>(s.window) : 1.0;
  motion_min_var_ = kMotionMinStd * kMotionMinStd;
  reset();
}

void Detector::reset() {
  primed_ = false;
  norm_dev_ut_ = dip_dev_deg_ = 0.0;
  for (int k = 0; k < kMaxSensors; ++k) {
    residual_primed_[k] = false;
    for (int a = 0; a < 3; ++a) residual_ut_[k][a] = 0.0;
  }
  dir_primed_ = false;
  for (int a = 0; a < 3; ++a) dir_mean_[a] = dir_var_[a] = dir_recent_mean_[a] = dir_recent_var_[a] = 0.0;
}

void Detector::update(const DetectorInput& in, DetectorResult& out) {
  out = DetectorResult{};
  if (!enabled_) return;

  int n = 0;
  double mean[3] = {0, 0, 0};
  for (int k = 0; k < sensors_; ++k)
    if (in.valid_mask & (1u << k)) {
      for (int a = 0; a < 3; ++a) mean[a] += in.field_ut[k][a];
      ++n;
    }
  if (n > 0)
    for (double& m : mean) m /= n;
  const double mean_norm = std::sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]);

  // Norm and dip (Section II: a clean field has the model's intensity and
  // inclination). The mean of the sensors is the field at their centroid
  // with the sensors' independent errors averaged down by √n.
  if (has_reference_ && n > 0 && mean_norm > 0.0 && std::isfinite(mean_norm)) {
    double down[3] = {0.0, 0.0, 1.0};  // FRD: +z is down when level
    if (in.accel) {
      const double an =
          std::sqrt(in.accel[0] * in.accel[0] + in.accel[1] * in.accel[1] + in.accel[2] * in.accel[2]);
      if (an > 0.0)
        for (int i = 0; i < 3; ++i) down[i] = -in.accel[i] / an;
    }
    double s = (mean[0] * down[0] + mean[1] * down[1] + mean[2] * down[2]) / mean_norm;
    s = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
    const double dip_dev = std::asin(s) * kRadToDeg - inclination_deg_;
    const double norm_dev = mean_norm - reference_ut_;
    if (!primed_) {
      norm_dev_ut_ = norm_dev;
      dip_dev_deg_ = dip_dev;
      primed_ = true;
    } else {
      norm_dev_ut_ = ema(norm_dev_ut_, norm_dev, alpha_);
      dip_dev_deg_ = ema(dip_dev_deg_, dip_dev, alpha_);
    }
    out.evidence[SKEWMAG_EVIDENCE_NORM] = std::fabs(norm_dev_ut_) * inv_tol_[SKEWMAG_EVIDENCE_NORM];
    out.evidence[SKEWMAG_EVIDENCE_DIP] = std::fabs(dip_dev_deg_) * inv_tol_[SKEWMAG_EVIDENCE_DIP];
    out.evidence_mask |= (1u << SKEWMAG_EVIDENCE_NORM) | (1u << SKEWMAG_EVIDENCE_DIP);
  }

  // Gradient: the residual of a uniform-field fit, b_k − b̄. A uniform field
  // (the Earth's, and a far source's) leaves only the sensors' noise there;
  // a near source's gradient across the centimetres between the sensors
  // does not. Each sensor's residual vector is smoothed before its norm is
  // taken, so white noise averages towards 0 instead of adding its χ mean,
  // and sqrt(Σ|r_k|²/(n−1)) is per-sensor rms independent of n.
  if (positions_known_ && n >= 2) {
    double sum_sq = 0.0;
    for (int k = 0; k < sensors_; ++k) {
      if (!(in.valid_mask & (1u << k))) {
        residual_primed_[k] = false;
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        const double r = in.field_ut[k][a] - mean[a];
        residual_ut_[k][a] = residual_primed_[k] ? ema(residual_ut_[k][a], r, alpha_) : r;
        sum_sq += residual_ut_[k][a] * residual_ut_[k][a];
      }
      residual_primed_[k] = true;
    }
    out.evidence[SKEWMAG_EVIDENCE_GRADIENT] =
        std::sqrt(sum_sq / (n - 1)) * inv_tol_[SKEWMAG_EVIDENCE_GRADIENT];
    out.evidence_mask |= 1u << SKEWMAG_EVIDENCE_GRADIENT;
  }

  // Correlation (Eq. 14): a sensor that a near source pulls away from the
  // others loses its joint correlation with them, but only a moving window
  // says anything (see kMotionMinStd).
  if (correlation_ && in.direction && in.joint_correlation) {
    for (int a = 0; a < 3; ++a) {
      const double d = finite_or_zero(in.direction[a]);
      if (!dir_primed_) {
        dir_mean_[a] = dir_recent_mean_[a] = d;
        dir_var_[a] = dir_recent_var_[a] = 0.0;
      } else {
        const double delta = d - dir_mean_[a];
        dir_mean_[a] += alpha_corr_ * delta;
        dir_var_[a] = (1.0 - alpha_corr_) * (dir_var_[a] + alpha_corr_ * delta * delta);
        const double dr = d - dir_recent_mean_[a];
        dir_recent_mean_[a] += alpha_recent_ * dr;
        dir_recent_var_[a] = (1.0 - alpha_recent_) * (dir_recent_var_[a] + alpha_recent_ * dr * dr);
      }
    }
    dir_primed_ = true;
    const bool filling = (in.engine_status & SKEWMAG_OUT_WINDOW_FILLING) != 0;
    int used = 0;
    for (int k = 0; k < sensors_; ++k) used += (in.used_mask >> k) & 1u;
    if (!filling && used >= 3) {
      double worst = -1.0;
      for (int a = 0; a < 3; ++a) {
        if (in.engine_status & (SKEWMAG_OUT_AXIS_QUIET_X << a)) continue;
        if (!(dir_var_[a] >= motion_min_var_) || !(dir_recent_var_[a] >= motion_min_var_ / 16.0)) continue;
        double lowest = 1.0;
        for (int k = 0; k < sensors_; ++k)
          if (in.used_mask & (1u << k)) {
            const double rho = finite_or_zero(in.joint_correlation[k][a]);
            if (rho < lowest) lowest = rho;
          }
        const double e = 1.0 - (lowest < 0.0 ? 0.0 : lowest);
        if (e > worst) worst = e;
      }
      if (worst >= 0.0) {
        out.evidence[SKEWMAG_EVIDENCE_CORRELATION] = worst * inv_tol_[SKEWMAG_EVIDENCE_CORRELATION];
        out.evidence_mask |= 1u << SKEWMAG_EVIDENCE_CORRELATION;
      }
    }
  }

  // The score: norm and dip are two views of one vector, the mean field
  // against the cone of Earth fields of intensity F and inclination I, so
  // they add in quadrature (with the default tolerances, 1 µT and 2° ≈ 1.7 µT
  // across the field, that is roughly the distance to the cone); gradient and
  // correlation answer other failure modes (a near source, a sensor pulled
  // away), so one strong witness suffices: the largest of the three.
  // docs/detection.md compares this with the plain max and the root-sum-square.
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(out.evidence[i])) {
      out.evidence[i] = 0.0;
      out.evidence_mask &= ~(1u << i);
    }
  const double norm_dip =
      std::sqrt(out.evidence[SKEWMAG_EVIDENCE_NORM] * out.evidence[SKEWMAG_EVIDENCE_NORM] +
                out.evidence[SKEWMAG_EVIDENCE_DIP] * out.evidence[SKEWMAG_EVIDENCE_DIP]);
  double score = norm_dip;
  if (out.evidence[SKEWMAG_EVIDENCE_GRADIENT] > score) score = out.evidence[SKEWMAG_EVIDENCE_GRADIENT];
  if (out.evidence[SKEWMAG_EVIDENCE_CORRELATION] > score) score = out.evidence[SKEWMAG_EVIDENCE_CORRELATION];
  if (!std::isfinite(score)) score = 0.0;
  out.score = score;
  out.disturbed = score > threshold_;
}

}  // namespace skewmag::fusion
