#include "fusion/gyro_aiding.hpp"

#include <cmath>

#include "fusion/heading.hpp"

namespace skewmag::fusion {

namespace {
constexpr double kDegPerRad = 57.295779513082320876798;

double wrap180(double deg) { return wrap_deg(deg + 180.0) - 180.0; }
}  // namespace

void GyroAiding::configure(const Settings& s) {
  enabled_ = s.gyro_aiding;
  declination_deg_ = s.declination_deg;
  q_angle_ = s.gyro_noise_dps_rthz * s.gyro_noise_dps_rthz;
  q_bias_ = s.gyro_bias_walk_dps_rts * s.gyro_bias_walk_dps_rts;
  p0_bias_ = s.gyro_bias_sigma_dps * s.gyro_bias_sigma_dps;
  r_mag_ = s.gyro_mag_sigma_deg * s.gyro_mag_sigma_deg;
  reset();
}

void GyroAiding::reset() {
  running_ = false;
  t_last_ = 0.0;
  rate_last_dps_ = 0.0;
  psi_deg_ = 0.0;
  bias_dps_ = 0.0;
  p_[0][0] = p_[0][1] = p_[1][0] = p_[1][1] = 0.0;
  refused_s_ = 0.0;
  clean_s_ = 0.0;
  t_seen_ = 0.0;
  seen_ = false;
  last_ = Written{};
}

double GyroAiding::heading_sigma_deg() const { return running_ ? std::sqrt(p_[0][0]) : 0.0; }
double GyroAiding::bias_sigma_dps() const { return running_ ? std::sqrt(p_[1][1]) : 0.0; }

double GyroAiding::vertical_rate_dps(const double (&w)[3], const double* accel) {
  if (!accel) return w[2] * kDegPerRad;
  const double n = std::sqrt(accel[0] * accel[0] + accel[1] * accel[1] + accel[2] * accel[2]);
  const double d[3] = {-accel[0] / n, -accel[1] / n, -accel[2] / n};
  const double c2 = d[1] * d[1] + d[2] * d[2];  // cos²θ
  if (c2 < 1e-6) return (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) * kDegPerRad;
  return (w[1] * d[1] + w[2] * d[2]) / c2 * kDegPerRad;
}

bool GyroAiding::level_enough(const double (&f)[3]) {
  const double n2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  // cos²θ = (f_y² + f_z²)/|f|²
  const double c = std::cos(kMaxPitchDeg / kDegPerRad);
  return f[1] * f[1] + f[2] * f[2] >= c * c * n2;
}

void GyroAiding::start(double z_deg, double r_deg2) {
  running_ = true;
  psi_deg_ = wrap_deg(z_deg);
  bias_dps_ = 0.0;
  p_[0][0] = r_deg2;
  p_[0][1] = p_[1][0] = 0.0;
  p_[1][1] = p0_bias_;
  refused_s_ = 0.0;
}

void GyroAiding::update(const skewmag_sample_set& in, skewmag_output& o) {
  last_ = Written{};
  if (!enabled_) return;
  if (!in.has_gyro) {
    // Without a rate the stage steps aside; it starts afresh when one returns.
    running_ = false;
    seen_ = false;
    clean_s_ = 0.0;
    return;
  }
  const double rate = vertical_rate_dps(in.gyro_rad_s, in.has_accel ? in.accel : nullptr);
  if (in.has_accel && !level_enough(in.accel)) {
    // Pitched steeply, ψ̇ = (q d_y + r d_z)/cos²θ amplifies every error of the
    // tilt; the filter steps aside and starts afresh when the platform is
    // back within kMaxPitchDeg.
    running_ = false;
    seen_ = false;
    clean_s_ = 0.0;
    return;
  }

  // What stages 1-3 offer as a correction, and how much it is worth.
  const std::uint32_t st = o.status;
  const bool valid = (st & SKEWMAG_OUT_HEADING_VALID) && !(st & SKEWMAG_OUT_HEADING_HELD);
  bool usable = false, clean = false;
  double r = r_mag_;
  if (o.heading_source == SKEWMAG_HEADING_DIPOLE) {
    clean = !(st & SKEWMAG_OUT_UNOBSERVABLE);
    usable = valid && clean;
    // The tracker's σ is per update and its errors are as correlated in time
    // as the fused heading's, so it scales R the way 1° scales r_mag_.
    if (std::isfinite(o.heading_sigma_deg) && o.heading_sigma_deg > 1.0)
      r = r_mag_ * o.heading_sigma_deg * o.heading_sigma_deg;
  } else if (o.heading_source == SKEWMAG_HEADING_FUSION) {
    clean = !(st & SKEWMAG_OUT_DISTURBED);
    usable = valid && clean;
  }
  const double z = o.magnetic_heading_deg;
  // The clean streak, over the time between sample sets (a gap restarts it).
  const double step = seen_ ? in.t - t_seen_ : 0.0;
  seen_ = true;
  t_seen_ = in.t;
  if (usable && step >= 0.0 && step <= kMaxGapS) clean_s_ += step;
  else clean_s_ = 0.0;
  if (clean_s_ < kSettleS) usable = false;

  double dt = 0.0;
  if (running_) {
    dt = in.t - t_last_;
    if (dt < 0.0 || dt > kMaxGapS) running_ = false;
  }
  bool corrected = false;
  if (!running_) {
    if (!usable) return;  // nothing to start from: the earlier stages' output stands
    start(z, r);
    corrected = true;
  } else {
    // Propagation over [t_last, t] with the mean of the two rates.
    const double w = 0.5 * (rate + rate_last_dps_) - bias_dps_;
    psi_deg_ = wrap_deg(psi_deg_ + w * dt);
    // P ← F P Fᵀ + Q, F = [1 −dt; 0 1].
    const double p00 = p_[0][0] - 2.0 * dt * p_[0][1] + dt * dt * p_[1][1] + q_angle_ * dt;
    const double p01 = p_[0][1] - dt * p_[1][1];
    const double p11 = p_[1][1] + q_bias_ * dt;
    p_[0][0] = p00;
    p_[0][1] = p_[1][0] = p01;
    p_[1][1] = p11;

    if (usable) {
      const double nu = wrap180(z - psi_deg_);
      const double s = p_[0][0] + r;
      const double gate = kGateDeg + kGateSigma * std::sqrt(p_[0][0]);
      if (std::fabs(nu) <= gate) {
        const double k0 = p_[0][0] / s, k1 = p_[0][1] / s;
        psi_deg_ = wrap_deg(psi_deg_ + k0 * nu);
        bias_dps_ += k1 * nu;  // P_ψb < 0 carries the sign of ψ̇ = rate − b
        // A bias beyond 3σ of its prior is a heading that moved, not a gyro.
        const double bmax = 3.0 * std::sqrt(p0_bias_);
        bias_dps_ = std::fmax(-bmax, std::fmin(bmax, bias_dps_));
        const double q00 = (1.0 - k0) * p_[0][0];
        const double q01 = (1.0 - k0) * p_[0][1];
        const double q11 = p_[1][1] - k1 * p_[0][1];
        p_[0][0] = q00;
        p_[0][1] = p_[1][0] = q01;
        p_[1][1] = q11;
        refused_s_ = 0.0;
        corrected = true;
      } else if ((refused_s_ += dt) >= kRecoveryS) {
        // The field has been called clean for that long: the gyro is the suspect.
        psi_deg_ = wrap_deg(z);
        p_[0][0] = r;
        p_[0][1] = p_[1][0] = 0.0;
        refused_s_ = 0.0;
        corrected = true;
      }
    } else if (!clean) {
      refused_s_ = 0.0;  // a refusal counts toward recovery only while called clean
    }
  }
  t_last_ = in.t;
  rate_last_dps_ = rate;
  // Keep P a covariance (round-off), and the σ meaningful.
  constexpr double kMaxVar = kMaxSigmaDeg * kMaxSigmaDeg;
  if (!(p_[0][0] > 1e-12)) p_[0][0] = 1e-12;
  if (p_[0][0] > kMaxVar) p_[0][0] = kMaxVar;
  if (!(p_[1][1] > 1e-12)) p_[1][1] = 1e-12;
  const double lim = std::sqrt(p_[0][0] * p_[1][1]);
  if (p_[0][1] > lim) p_[0][1] = p_[1][0] = lim;
  if (p_[0][1] < -lim) p_[0][1] = p_[1][0] = -lim;
  if (!std::isfinite(psi_deg_) || !std::isfinite(bias_dps_)) {
    running_ = false;  // cannot happen with validated input; never report NaN
    return;
  }

  last_.applied = true;
  last_.corrected = corrected;
  last_.status_set = SKEWMAG_OUT_GYRO_AIDED | SKEWMAG_OUT_HEADING_VALID;
  last_.status_clear = SKEWMAG_OUT_HEADING_HELD;
  last_.source = corrected ? o.heading_source : SKEWMAG_HEADING_GYRO;
  last_.magnetic_heading_deg = psi_deg_;
  last_.heading_deg = wrap_deg(psi_deg_ + declination_deg_);
  last_.sigma_deg = std::sqrt(p_[0][0]);
  write(o);
}

void GyroAiding::write(skewmag_output& o) const {
  o.status = (o.status & ~last_.status_clear) | last_.status_set;
  o.heading_source = last_.source;
  o.magnetic_heading_deg = last_.magnetic_heading_deg;
  o.heading_deg = last_.heading_deg;
  o.heading_sigma_deg = last_.sigma_deg;
}

void GyroAiding::apply_last(skewmag_output& o) const {
  if (last_.applied) write(o);
}

}  // namespace skewmag::fusion
