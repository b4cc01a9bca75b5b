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

// The gyro evidence (docs/detection.md). The line through e = ψ_mag − ψ_gyro
// forgets with this time constant: long against a disturbance (a magnet
// carried past, a corridor's rebar), short against the gyro's bias walk.
// 30..120 s measured alike on the corridor.
constexpr double kGyroFitTimeS = 60.0;
// The line predicts once its clean sets span time: a weighted variance of
// their times of 2 s² is about 5 s of them.
constexpr double kGyroFitMinVarS2 = 2.0;
// With no clean set for this long the prediction is the gyro's alone, whose
// bias walk has made it worthless: start again.
constexpr double kGyroFitMaxGapS = 120.0;
// A gap or a step back in time breaks the integration.
constexpr double kGyroMaxStepS = 1.0;
// The vertical's attitude filter. The accelerometer pulls it with this time
// constant while the platform turns slower than kTurnGateDps, and not at all
// while it turns faster: a turn at ω with speed v adds ω·v of centripetal
// acceleration, a tilt of ω·v/g, which is 0.5° at 10°/s and 0.5 m/s (the
// corridor's U-turns, 57°/s, tilt the accelerometer by 3°). Between turns
// the short time constant keeps the vertical on the accelerometer's and lets
// the integral learn the gyro's horizontal bias within seconds; through a
// turn the gyro carries it. A tilt error ε turns ψ_mag by about tan(I)·ε
// (×2.1 in Munich). Measured on the corridor (seeds 1..3, tilt rms against
// the true vertical): the accelerometer 0.96°, this filter 0.65°, the
// previous one (10 s, no gate) 1.32°; τ 0.5..2 s and gates 5..40°/s alike.
constexpr double kDownTimeS = 1.0;
constexpr double kTurnGateDps = 10.0;
// Speeding up or braking in a straight line tilts the accelerometer's
// vertical as a turn does (0.5 m/s²: 2.9°) with no rotation for the gyro to
// see, so the accelerometer then disagrees with the filter's vertical by
// more than its noise (300 µg/√Hz: 0.1° at 100 Hz). Beyond kAccelGateDeg
// the filter coasts on the gyro; if the disagreement lasts kAccelRecoverS it
// is the filter that is wrong (a jolt the gyro missed), and it follows the
// accelerometer again until they agree. Only after they have agreed: after
// a fast turn (or a restart) it follows the accelerometer until they do, as
// its own drift through the turn is the likelier cause then. 2°: at 1° and
// 1.5° the filter's own drift through the turntable's gated 12 s ramps
// already trips it (magnet-pass FP 4.5 % and 1.4 %); corridor-stops FP
// 2.99 → 1.14 % (docs/detection.md). Gentler accelerations (< 0.34 m/s²)
// pass the gate.
constexpr double kAccelGateDeg = 2.0;
constexpr double kAccelRecoverS = 5.0;
// ψ̇ = ω·down only while the platform is not steeply tilted (cos 60°).
constexpr double kMinDownZ = 0.5;
// Below this horizontal field (µT) the magnetometer heading means nothing.
constexpr double kMinHorizontalUt = 1.0;

double wrap180(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0.0) a += 360.0;
  return a - 180.0;
}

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
  // gyro_aiding 0 means the library ignores the gyro altogether.
  detect_gyro_ = s.detect_gyro && s.gyro_aiding;
  inv_gyro_tol_ = 1.0 / s.gyro_heading_tolerance_deg;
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
  gyro_restart();
}

void Detector::gyro_restart() {
  gyro_primed_ = false;
  gyro_t_ = gyro_rate_dps_ = gyro_psi_deg_ = 0.0;
  down_[0] = down_[1] = 0.0;
  down_[2] = 1.0;
  tilt_bias_[0] = tilt_bias_[1] = tilt_bias_[2] = 0.0;
  disagree_s_ = 0.0;
  vertical_agreed_ = false;
  fit_s0_ = fit_s1_ = fit_s2_ = fit_se_ = fit_ste_ = 0.0;
  last_clean_t_ = 0.0;
  departure_deg_ = 0.0;
  departure_primed_ = false;
}

// The vertical, from a small attitude filter run first on every set with a
// rate, so that the dip evidence and the gyro heading both read it. Sets
// vertical_ok_ and vertical_dt_ (0 on the set that (re)starts it).
void Detector::track_vertical(const DetectorInput& in) {
  vertical_ok_ = false;
  vertical_dt_ = 0.0;
  double d_now[3] = {0.0, 0.0, 1.0};
  if (in.accel) {
    const double an =
        std::sqrt(in.accel[0] * in.accel[0] + in.accel[1] * in.accel[1] + in.accel[2] * in.accel[2]);
    if (!(an > 0.0) || !std::isfinite(an)) return;
    for (int i = 0; i < 3; ++i) d_now[i] = -in.accel[i] / an;
  }
  const double dt = in.t - gyro_t_;
  if (!gyro_primed_ || !(dt > 0.0) || dt > kGyroMaxStepS) {
    gyro_restart();
    gyro_primed_ = true;
    gyro_t_ = in.t;
    last_clean_t_ = in.t;
    for (int i = 0; i < 3; ++i) down_[i] = d_now[i];
    vertical_agreed_ = true;
    gyro_rate_dps_ = (in.gyro[0] * down_[0] + in.gyro[1] * down_[1] + in.gyro[2] * down_[2]) * kRadToDeg;
    vertical_ok_ = true;
    return;
  }
  gyro_t_ = in.t;
  // The vertical from a small attitude filter (Mahony's complementary filter
  // on one vector): the gyro turns it (a fixed direction seen from the body
  // moves as ḋ = −ω × d), the accelerometer pulls it back through a
  // proportional rate (time constant kDownTimeS) and an integral one that
  // learns the gyro's bias about the horizontal axes; both stop while the
  // platform turns fast (kTurnGateDps), so a turn's centripetal acceleration
  // does not tilt it, and while the accelerometer disagrees with it by more
  // than kAccelGateDeg (a straight-line acceleration), for kAccelRecoverS.
  const double turn_dps =
      std::fabs(in.gyro[0] * down_[0] + in.gyro[1] * down_[1] + in.gyro[2] * down_[2]) * kRadToDeg;
  const double err[3] = {down_[1] * d_now[2] - down_[2] * d_now[1], down_[2] * d_now[0] - down_[0] * d_now[2],
                         down_[0] * d_now[1] - down_[1] * d_now[0]};  // d × a: rotates d towards a
  const double sin_off = std::sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2]);
  bool follow = turn_dps < kTurnGateDps;
  const bool off = sin_off > std::sin(kAccelGateDeg / kRadToDeg);
  if (!follow) {
    vertical_agreed_ = false;  // a fast turn leaves it to the gyro alone: it may have drifted
  } else if (!off) {
    vertical_agreed_ = true;
    disagree_s_ = 0.0;
  } else if (vertical_agreed_) {  // they agreed, and now the accelerometer moves alone
    disagree_s_ += dt;
    follow = disagree_s_ > kAccelRecoverS;
    if (follow) vertical_agreed_ = false;
  }
  const double kp = follow ? 1.0 / kDownTimeS : 0.0, ki = 0.25 * kp * kp;
  double w[3];
  for (int i = 0; i < 3; ++i) {
    tilt_bias_[i] += ki * err[i] * dt;
    w[i] = in.gyro[i] - tilt_bias_[i] - kp * err[i];
  }
  const double wxd[3] = {w[1] * down_[2] - w[2] * down_[1], w[2] * down_[0] - w[0] * down_[2],
                         w[0] * down_[1] - w[1] * down_[0]};
  double dn = 0.0;
  for (int i = 0; i < 3; ++i) {
    down_[i] -= wxd[i] * dt;
    dn += down_[i] * down_[i];
  }
  dn = std::sqrt(dn);
  if (!(dn > 0.0)) {
    gyro_primed_ = false;
    return;
  }
  for (double& v : down_) v /= dn;
  if (down_[2] < kMinDownZ) {  // restarts once level again
    gyro_primed_ = false;
    return;
  }
  vertical_ok_ = true;
  vertical_dt_ = dt;
}

// A disturbance across the magnetic meridian rotates the field about the
// vertical: norm and dip stay, the magnetometer heading turns and the gyro
// does not. Its departure from the gyro-propagated heading is the evidence;
// the offset between the two (the gyro's start and bias) is learnt on the
// sets the other evidence calls clean, so a sustained disturbance does not
// teach the reference itself.
void Detector::gyro_evidence(const DetectorInput& in, const double mean[3], bool clean, DetectorResult& out) {
  if (!vertical_ok_ || !(vertical_dt_ > 0.0)) return;
  const double dt = vertical_dt_;
  // ψ̇ = ω·down (the rate about the vertical), trapezoidal.
  const double rate = (in.gyro[0] * down_[0] + in.gyro[1] * down_[1] + in.gyro[2] * down_[2]) * kRadToDeg;
  gyro_psi_deg_ = wrap180(gyro_psi_deg_ + 0.5 * (gyro_rate_dps_ + rate) * dt);
  gyro_rate_dps_ = rate;

  // Move the line's time origin to now and forget.
  fit_s2_ += dt * (dt * fit_s0_ - 2.0 * fit_s1_);
  fit_s1_ -= dt * fit_s0_;
  fit_ste_ -= dt * fit_se_;
  const double lambda = std::exp(-dt / kGyroFitTimeS);
  fit_s0_ *= lambda;
  fit_s1_ *= lambda;
  fit_s2_ *= lambda;
  fit_se_ *= lambda;
  fit_ste_ *= lambda;
  if (in.t - last_clean_t_ > kGyroFitMaxGapS) {
    fit_s0_ = fit_s1_ = fit_s2_ = fit_se_ = fit_ste_ = 0.0;
    last_clean_t_ = in.t;
  }

  // The magnetometer heading of the mean field, tilt-compensated with the
  // smoothed vertical: forward = x − (x·d)d, right = d × forward (FRD).
  const double fwd[3] = {1.0 - down_[0] * down_[0], -down_[0] * down_[1], -down_[0] * down_[2]};
  const double right[3] = {down_[1] * fwd[2] - down_[2] * fwd[1], down_[2] * fwd[0] - down_[0] * fwd[2],
                           down_[0] * fwd[1] - down_[1] * fwd[0]};
  const double bf = mean[0] * fwd[0] + mean[1] * fwd[1] + mean[2] * fwd[2];
  const double br = mean[0] * right[0] + mean[1] * right[1] + mean[2] * right[2];
  const double fn = std::sqrt(fwd[0] * fwd[0] + fwd[1] * fwd[1] + fwd[2] * fwd[2]);
  if (!(fn > 0.0) || !(std::sqrt(bf * bf + br * br) / fn >= kMinHorizontalUt)) return;
  const double e = wrap180(std::atan2(-br, bf) * kRadToDeg - gyro_psi_deg_);

  // The line's value now (τ = 0): intercept a of e = a + b·τ.
  double predicted = e;
  bool ready = false;
  if (fit_s0_ > 0.0) {
    const double mt = fit_s1_ / fit_s0_;
    const double var_t = fit_s2_ / fit_s0_ - mt * mt;
    if (var_t >= kGyroFitMinVarS2) {
      predicted = (fit_s2_ * fit_se_ - fit_s1_ * fit_ste_) / (fit_s0_ * fit_s0_ * var_t);
      ready = std::isfinite(predicted);
    } else {
      predicted = fit_se_ / fit_s0_;
    }
  }
  if (!std::isfinite(predicted)) {
    gyro_primed_ = false;
    return;
  }
  const double departure = wrap180(e - predicted);
  if (ready) {
    departure_deg_ = departure_primed_ ? ema(departure_deg_, departure, alpha_) : departure;
    departure_primed_ = true;
    const double ev = std::fabs(departure_deg_) * inv_gyro_tol_;
    if (std::isfinite(ev)) {
      out.evidence_gyro = ev;
      out.evidence_mask |= SKEWMAG_EVIDENCE_MASK_GYRO;
    }
  } else {
    departure_primed_ = false;
  }
  if (clean) {
    // At τ = 0 only the zeroth sums change; e is unwrapped against the line.
    // Only the sets the other evidence calls clean teach the line (weights
    // 1 − score or (1 − score)^k, tried, only move along the same TP/FP
    // curve). Not its own flag: in a corridor, which never is clean, a line
    // that refused what it flags locked onto a wrong reference (FP 37 %).
    // The price: a lasting cross-meridian offset is flagged at its onset
    // and then learnt within seconds (docs/detection.md).
    fit_s0_ += 1.0;
    fit_se_ += predicted + departure;
    last_clean_t_ = in.t;
  }
  // Keep the line's values near [−180, 180): shift every stored e by 360°.
  if (std::fabs(predicted) > 180.0 && fit_s0_ > 0.0) {
    const double shift = 360.0 * std::round(predicted / 360.0);
    fit_se_ -= shift * fit_s0_;
    fit_ste_ -= shift * fit_s1_;
  }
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
  // Only with a reading, as gyro_evidence: the two share the time step, and
  // ψ_gyro integrates across a set without one.
  vertical_ok_ = false;
  if (detect_gyro_ && in.gyro && n > 0) track_vertical(in);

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
    // With a gyro there are two verticals that fail differently: a robot's
    // turn (0.5 m/s² centripetal in the corridor's U-turns) tilts the
    // accelerometer's by 3°, which alone put the dip over its tolerance on
    // clean sets (corridor seed 4: 22 % FP); the filter's drifts with the
    // gyro's horizontal bias while it turns fast for long (the turntable's
    // 12 s ramps: with it alone, magnet-pass FP 0.3 → 3.4 %). A disturbance
    // moves both dips alike, so the smaller deviation is the evidence.
    auto dip_of = [&](const double* dw) {
      double s = (mean[0] * dw[0] + mean[1] * dw[1] + mean[2] * dw[2]) / mean_norm;
      s = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
      return std::asin(s) * kRadToDeg - inclination_deg_;
    };
    const double dip_dev = dip_of(down);
    const double dip_filt = vertical_ok_ ? dip_of(down_) : dip_dev;
    const double norm_dev = mean_norm - reference_ut_;
    if (!primed_) {
      norm_dev_ut_ = norm_dev;
      dip_dev_deg_ = dip_dev;
      dip_filt_deg_ = dip_filt;
      primed_ = true;
    } else {
      norm_dev_ut_ = ema(norm_dev_ut_, norm_dev, alpha_);
      dip_dev_deg_ = ema(dip_dev_deg_, dip_dev, alpha_);
      dip_filt_deg_ = ema(dip_filt_deg_, dip_filt, alpha_);
    }
    if (!vertical_ok_) dip_filt_deg_ = dip_dev_deg_;
    out.evidence[SKEWMAG_EVIDENCE_NORM] = std::fabs(norm_dev_ut_) * inv_tol_[SKEWMAG_EVIDENCE_NORM];
    out.evidence[SKEWMAG_EVIDENCE_DIP] =
        std::fmin(std::fabs(dip_dev_deg_), std::fabs(dip_filt_deg_)) * inv_tol_[SKEWMAG_EVIDENCE_DIP];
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

  // The score: norm, dip and the gyro heading are three views of one vector,
  // the mean field's departure from the Earth's: along it, across it in the
  // magnetic meridian, across the meridian (1.2 µT, 1.75° ≈ 1.5 µT and 6° ≈
  // 2.2 µT with the defaults in Munich), so they add in quadrature, the
  // length of that vector in tolerances; gradient and correlation answer
  // other failure modes (a near source, a sensor pulled away), so one strong
  // witness suffices: the largest. docs/detection.md compares this with the
  // plain max and the root-sum-square of all.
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
  // The gyro evidence learns its reference on the sets the others call clean.
  if (detect_gyro_ && in.gyro && n > 0) {
    gyro_evidence(in, mean, !(score > threshold_), out);
    const double field = std::sqrt(norm_dip * norm_dip + out.evidence_gyro * out.evidence_gyro);
    if (field > score) score = field;
  }
  out.score = score;
  out.disturbed = score > threshold_;
}

}  // namespace skewmag::fusion
