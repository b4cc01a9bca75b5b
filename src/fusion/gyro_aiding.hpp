// Stage 4 of Fusion::update: gyroscope aiding. An error-state Kalman filter
// over the magnetic heading ψ and the bias b of the rate about the vertical
// (the gyro's z bias when level). The gyro propagates ψ on every sample set
// that carries one; the heading of the earlier stages corrects it only where
// they say it can be trusted:
//   - the configured method's heading (source FUSION) when it is valid and the
//     detector did not set SKEWMAG_OUT_DISTURBED;
//   - METHOD_DIPOLE's compensated heading (source DIPOLE) even while
//     DISTURBED, unless the tracker set SKEWMAG_OUT_UNOBSERVABLE, weighted by
//     the fused heading's R times the tracker's own heading_sigma_deg² (in
//     °², when above 1);
// and never a HELD heading. A correction that disagrees with the prediction
// by more than kGateDeg plus kGateSigma of the prediction's σ is refused as
// well (a disturbance the detector missed); only while the detector keeps saying "clean" for
// kRecoveryS seconds of refusals is the heading re-seeded from the magnetic
// one (the gyro, not the field, is then the suspect). Fixed size, no
// allocation, double arithmetic (a few dozen operations per update).
#pragma once

#include <cstdint>

#include "fusion/settings.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::fusion {

class GyroAiding {
 public:
  // Innovation gate: refused beyond kGateDeg + kGateSigma·√P_ψψ. Not in σ of
  // the innovation: R stands for correlated errors and would open the gate
  // wide enough for any disturbance.
  static constexpr double kGateDeg = 10.0;
  static constexpr double kGateSigma = 3.0;
  // Refusals while the detector says clean before the heading is re-seeded.
  static constexpr double kRecoveryS = 10.0;
  // A correction is taken only after its source has been called clean (and
  // valid) for this long without a break: the detector's evidence lags the
  // onset of a disturbance and is thin while its windows fill, and one
  // wrongly taken stretch teaches the filter a wrong bias.
  static constexpr double kSettleS = 1.0;
  // A gap longer than this between gyro samples restarts the filter (the rate
  // in between is unknown).
  static constexpr double kMaxGapS = 1.0;
  // Beyond this pitch (from the accelerometer) the stage steps aside.
  static constexpr double kMaxPitchDeg = 60.0;
  // Upper bound of the reported σ: beyond it a heading says nothing.
  static constexpr double kMaxSigmaDeg = 180.0;

  void configure(const Settings& s);
  void reset();

  // `in` validated by the C API; `o` holds stages 1-3's output and gets the
  // filtered heading when the sample set has a gyro and aiding is on.
  void update(const skewmag_sample_set& in, skewmag_output& o);
  // Re-applies what the latest update() wrote (for Fusion::last_output).
  void apply_last(skewmag_output& o) const;

  // State, for tests and diagnostics.
  bool running() const { return running_; }
  double heading_deg() const { return psi_deg_; }
  double bias_dps() const { return bias_dps_; }
  double heading_sigma_deg() const;
  double bias_sigma_dps() const;

  // Rate about the vertical, °/s, from the body rate ω (rad/s, FRD) and the
  // specific force (null: level). The Euler yaw rate ψ̇ = (q sinφ + r cosφ)/cosθ
  // written with down = −f/|f| = (−sinθ, sinφ cosθ, cosφ cosθ):
  // ψ̇ = (q d_y + r d_z)/(d_y² + d_z²). Near θ = ±90° (no defined heading) the
  // projection ω·d is used instead.
  static double vertical_rate_dps(const double (&gyro_rad_s)[3], const double* accel);
  // Whether the specific force f (m/s², platform) is within kMaxPitchDeg of level.
  static bool level_enough(const double (&f)[3]);

 private:
  void start(double z_deg, double r_deg2);
  void write(skewmag_output& o) const;

  bool enabled_ = true;
  double declination_deg_ = 0.0;
  double q_angle_ = 0.0;  // (°)²/s, angle random walk
  double q_bias_ = 0.0;   // (°/s)²/s, bias random walk
  double p0_bias_ = 0.0;  // (°/s)², initial bias variance
  double r_mag_ = 0.0;    // (°)², the fused heading as a measurement

  bool running_ = false;
  double t_last_ = 0.0;
  double rate_last_dps_ = 0.0;
  double psi_deg_ = 0.0;   // magnetic heading, [0, 360)
  double bias_dps_ = 0.0;
  double p_[2][2] = {{0, 0}, {0, 0}};
  double refused_s_ = 0.0;  // refused corrections while the detector said clean
  double clean_s_ = 0.0;    // how long the correction source has been clean and valid
  double t_seen_ = 0.0;     // time of the previous sample set with a gyro
  bool seen_ = false;

  // What the latest update() wrote (applied == false: it left o alone).
  struct Written {
    bool applied = false;
    bool corrected = false;
    std::uint32_t status_set = 0, status_clear = 0;
    skewmag_heading_source source = SKEWMAG_HEADING_FUSION;
    double heading_deg = 0.0, magnetic_heading_deg = 0.0, sigma_deg = 0.0;
  } last_;
};

}  // namespace skewmag::fusion
