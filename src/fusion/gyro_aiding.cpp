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
  d_deg_ = 0.0;
  for (auto& row : p_)
    for (double& v : row) v = 0.0;
  flagged_deg_ = sd_prev_ = kFlaggedFloorDeg;
  refused_s_ = flag_refused_s_ = outlier_s_ = 0.0;
  clean_s_ = 0.0;
  was_trusted_ = false;
  ever_trusted_ = false;
  valid_s_ = 0.0;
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

// ψ = z − d with d ~ N(0, d_var): ψ and d start anticorrelated.
void GyroAiding::start(double z_deg, double r_deg2, double d_var_deg2) {
  running_ = true;
  psi_deg_ = wrap_deg(z_deg);
  bias_dps_ = 0.0;
  d_deg_ = 0.0;
  for (auto& row : p_)
    for (double& v : row) v = 0.0;
  p_[0][0] = r_deg2 + d_var_deg2;
  p_[0][2] = p_[2][0] = -d_var_deg2;
  p_[2][2] = d_var_deg2;
  p_[1][1] = p0_bias_;
  refused_s_ = 0.0;
}

void GyroAiding::update(const skewmag_sample_set& in, skewmag_output& o, double fused_sigma_deg) {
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

  // What stages 1-3 offer as a measurement, and how much it is worth.
  const std::uint32_t st = o.status;
  const double z = o.magnetic_heading_deg;
  const bool valid = (st & SKEWMAG_OUT_HEADING_VALID) && !(st & SKEWMAG_OUT_HEADING_HELD) && std::isfinite(z);
  bool trusted = false, clean = false;
  double r = r_mag_;
  // The σ the heading comes with: the tracker's for its compensated heading;
  // for the fused heading stage 5's (METHOD_DIPOLE's fallback to it states
  // a held σ that grows with time, not that heading's).
  const double stated = o.heading_source == SKEWMAG_HEADING_DIPOLE ? o.heading_sigma_deg : fused_sigma_deg;
  const double sigma_in = std::isfinite(stated) && stated > 0.0 ? stated : 0.0;
  if (o.heading_source == SKEWMAG_HEADING_DIPOLE) {
    clean = !(st & SKEWMAG_OUT_UNOBSERVABLE);
    // The tracker's σ is per update and its errors are as correlated in time
    // as the fused heading's, so it scales R the way 1° scales r_mag_.
    // Through a disturbance its σ is the model's, often optimistic: at least
    // kDipoleSigmaFloorDeg.
    const double sd = (st & SKEWMAG_OUT_DISTURBED) ? std::fmax(sigma_in, kDipoleSigmaFloorDeg) : sigma_in;
    if (sd > 1.0) r = r_mag_ * sd * sd;
  } else if (o.heading_source == SKEWMAG_HEADING_FUSION) {
    // Unflagged, or flagged but mildly: see kTrustScore.
    clean = !(st & SKEWMAG_OUT_DISTURBED) || o.disturbance_score <= kTrustScore;
  }
  // The clean streak, over the time between sample sets (a gap restarts it).
  const double step = seen_ ? in.t - t_seen_ : 0.0;
  seen_ = true;
  t_seen_ = in.t;
  if (valid && clean && step >= 0.0 && step <= kMaxGapS) clean_s_ += step;
  else clean_s_ = 0.0;
  trusted = valid && clean && clean_s_ >= kSettleS;
  if (valid && step >= 0.0 && step <= kMaxGapS) valid_s_ += step;
  else valid_s_ = 0.0;
  if (valid && !trusted) {
    // At once up, slowly down (the stated σ jitters from sample to sample).
    const double target = std::fmin(std::fmax(kFlaggedFloorDeg, kFlaggedGain * sigma_in), kMaxSigmaDeg);
    const double dts = std::fmax(0.0, std::fmin(step, kMaxGapS));
    flagged_deg_ = target >= flagged_deg_ ? target
                                          : target + (flagged_deg_ - target) * std::exp(-dts / kFlaggedReleaseS);
  }
  // A heading whose stated error is that large says nothing: the gyro carries.
  const bool measured = valid && (trusted || flagged_deg_ <= kMaxFlaggedSigmaDeg);

  double dt = 0.0;
  if (running_) {
    dt = in.t - t_last_;
    if (dt < 0.0 || dt > kMaxGapS) running_ = false;
  }
  bool corrected = false;
  if (!running_) {
    if (!valid) return;  // nothing to start from: the earlier stages' output stands
    // The dipole tracker (its heading, or its fallback flagged UNOBSERVABLE)
    // compensates within seconds of the start: a flagged start waits for it.
    const bool tracker = o.heading_source == SKEWMAG_HEADING_DIPOLE || (st & SKEWMAG_OUT_UNOBSERVABLE);
    if (!measured || (!trusted && tracker && valid_s_ < kTrackerWaitS)) return;
    sd_prev_ = trusted ? kTrustedSigmaDeg : flagged_deg_;
    start(z, r, sd_prev_ * sd_prev_);
    ever_trusted_ = trusted;
    corrected = trusted;
  } else {
    // Propagation over [t_last, t] with the mean of the two rates.
    const double w = 0.5 * (rate + rate_last_dps_) - bias_dps_;
    psi_deg_ = wrap_deg(psi_deg_ + w * dt);
    // d: Gauss-Markov with the σ the earlier stages state for their heading.
    // When that σ falls, the disturbance shrank: d and its covariances scale
    // down with it. When it rises, a new disturbance adds to the old one:
    // its variance is added, d's estimate stays.
    // x ← F x with F = [1 −dt 0; 0 1 0; 0 0 φ·min(1, σ_d/σ_d,prev)].
    const double sd = trusted ? kTrustedSigmaDeg : flagged_deg_;
    const double tau = trusted ? kTrustedTauS : kFlaggedTauS;
    const double phi = std::exp(-dt / tau);
    const double scale = phi * std::fmin(1.0, sd / sd_prev_);
    d_deg_ = wrap180(d_deg_ * scale);
    const double turn = std::fabs(w * dt);
    const double rise = sd > sd_prev_ ? sd * sd - sd_prev_ * sd_prev_ : 0.0;
    const double qd = sd * sd * (1.0 - phi * phi + turn / kTurnDecorrelationDeg) + rise;
    sd_prev_ = sd;
    double f[3][3] = {{1.0, -dt, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, scale}};
    double fp[3][3], n[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) fp[i][j] = f[i][0] * p_[0][j] + f[i][1] * p_[1][j] + f[i][2] * p_[2][j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) n[i][j] = fp[i][0] * f[j][0] + fp[i][1] * f[j][1] + fp[i][2] * f[j][2];
    n[0][0] += q_angle_ * dt;
    n[1][1] += q_bias_ * dt;
    n[2][2] += qd;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p_[i][j] = 0.5 * (n[i][j] + n[j][i]);
    if (trusted && !ever_trusted_) {
      // The first trusted heading since a flagged start is the better start
      // (the bias learnt so far stays).
      const double b = bias_dps_, pb = p_[1][1];
      start(z, r, kTrustedSigmaDeg * kTrustedSigmaDeg);
      bias_dps_ = b;
      p_[1][1] = pb;
      sd_prev_ = kTrustedSigmaDeg;
      ever_trusted_ = true;
      corrected = true;
    } else if (trusted && !was_trusted_) {
      // What ψ gathered while flagged is the disturbance's leakage through d,
      // not evidence about b: the first trusted heading must not teach the
      // bias the offset it corrects.
      p_[0][1] = p_[1][0] = p_[1][2] = p_[2][1] = 0.0;
    }
    if (measured && !corrected) {
      // z = ψ + d + v: H = [1 0 1].
      const double nu = wrap180(z - psi_deg_ - d_deg_);
      const double ph[3] = {p_[0][0] + p_[0][2], p_[1][0] + p_[1][2], p_[2][0] + p_[2][2]};
      const double hph = ph[0] + ph[2];
      const double s = hph + r;
      const double gate = (trusted ? kGateDeg : kFlaggedGateDeg) + kGateSigma * std::sqrt(std::fmax(hph, 0.0));
      if (std::fabs(nu) <= gate) {
        // The tracker's compensated heading through a disturbance corrects ψ
        // but does not teach b: its errors wander for seconds with a σ that
        // does not show it (b is a "consider" state then, Joseph form below).
        const bool consider_b = o.heading_source == SKEWMAG_HEADING_DIPOLE && (st & SKEWMAG_OUT_DISTURBED);
        const double k[3] = {ph[0] / s, consider_b ? 0.0 : ph[1] / s, ph[2] / s};
        psi_deg_ = wrap_deg(psi_deg_ + k[0] * nu);
        bias_dps_ += k[1] * nu;  // P_ψb < 0 carries the sign of ψ̇ = rate − b
        d_deg_ = wrap180(d_deg_ + k[2] * nu);
        // A bias beyond 3σ of its prior is a heading that moved, not a gyro.
        const double bmax = 3.0 * std::sqrt(p0_bias_);
        bias_dps_ = std::fmax(-bmax, std::fmin(bmax, bias_dps_));
        // P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ (any K), with PHᵀ = ph and HP = phᵀ.
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) n[i][j] = p_[i][j] - k[i] * ph[j] - ph[i] * k[j] + k[i] * k[j] * s;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) p_[i][j] = 0.5 * (n[i][j] + n[j][i]);
        flag_refused_s_ = 0.0;
        if (trusted) {
          refused_s_ = 0.0;
          corrected = true;
        }
      } else if (!trusted) {
        // Refused for long: d no longer describes the disturbance (it kept
        // an onset's or a flip's residue); it starts again from its prior.
        if ((flag_refused_s_ += dt) >= kFlaggedReopenS) {
          d_deg_ = 0.0;
          p_[0][2] = p_[2][0] = p_[1][2] = p_[2][1] = 0.0;
          p_[2][2] = flagged_deg_ * flagged_deg_;
          flag_refused_s_ = 0.0;
        }
      } else if ((refused_s_ += dt) >= kRecoveryS) {
        // The field has been called clean for that long: the gyro is the suspect.
        const double b = bias_dps_, pb = p_[1][1];
        start(z, r, kTrustedSigmaDeg * kTrustedSigmaDeg);
        bias_dps_ = b;
        p_[1][1] = pb;
        corrected = true;
      }
    }
    if (!(valid && clean)) refused_s_ = 0.0;  // a refusal counts toward recovery only while called clean
    // The flagged heading keeps disagreeing with ψ by more than its own σ
    // allows (kOutlierSigma of it, whether d took the difference or the gate
    // refused it): ψ, not the field, is the suspect (a wrong trusted heading
    // before, a wrong bias): hand ψ back to it.
    const double apart = wrap180(z - psi_deg_);
    if (measured && !trusted && std::fabs(apart) > kOutlierSigma * flagged_deg_) {
      if ((outlier_s_ += dt) >= kHandBackS) {
        psi_deg_ = wrap_deg(z);
        p_[0][0] += apart * apart;
        d_deg_ = 0.0;
        p_[0][1] = p_[1][0] = p_[0][2] = p_[2][0] = p_[1][2] = p_[2][1] = 0.0;
        p_[2][2] = flagged_deg_ * flagged_deg_;
        outlier_s_ = 0.0;
      }
    } else {
      outlier_s_ = 0.0;
    }
  }
  t_last_ = in.t;
  rate_last_dps_ = rate;
  was_trusted_ = trusted;
  // Keep P a covariance (round-off), and the σ meaningful.
  constexpr double kMaxVar = kMaxSigmaDeg * kMaxSigmaDeg;
  for (int i = 0; i < 3; ++i) {
    if (!(p_[i][i] > 1e-12)) p_[i][i] = 1e-12;
    if (p_[i][i] > kMaxVar) p_[i][i] = kMaxVar;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const double lim = std::sqrt(p_[i][i] * p_[j][j]);
      const double c = std::fmax(-lim, std::fmin(lim, p_[i][j]));
      p_[i][j] = p_[j][i] = c;
    }
  if (!std::isfinite(psi_deg_) || !std::isfinite(bias_dps_) || !std::isfinite(d_deg_)) {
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
