// Gyro-free gradient compensation (METHOD_DIPOLE, issue 10; beyond the
// paper): the field at sensor k's position r_k (platform frame) is modelled as
//
//   h_k = Q(ψ)·( B_e + D(m, Q(ψ)ᵀ·r_k − s) ),   Q(ψ) = C_pl·Rz(ψ)ᵀ,
//
// with B_e = F·(cos I, 0, sin I) the Earth's field in the level magnetic
// frame L (north, east, down, origin at the platform's reference point), C_pl
// the tilt (level → platform) from gravity, ψ the magnetic heading and D the
// field of a point dipole of moment m at s, both fixed in L (so a magnet
// fixed in the room stays put while the platform turns and its rotation
// samples the source from many points). A bank of extended Kalman filters
// over x = [ψ, ψ̇, s, m, v, b_k] runs side by side, each started from a coarse
// grid of (position, heading) hypotheses whose moment follows by linear least
// squares; the filter with the smallest accumulated normalised innovation
// gives the heading. Three kinds of source share the bank: permanent and
// fixed in the room, permanent and moving (constant velocity v: a magnet
// carried past), and induced (soft iron magnetised by the Earth's field, so
// m = µ·B̂_e, one scalar).
//
// Fixed-size Eigen types only; update() never allocates. The grid search runs
// at the start, when the innovations say the model broke (a source appeared
// or left), and one slot every reseed period otherwise: its cost is bounded
// by the grid size (kGridCandidates).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "fusion/settings.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::fusion {

using DVec3 = Eigen::Vector3d;
using DMat3 = Eigen::Matrix3d;

// Field of a point dipole (moment m, A·m²) at offset d (m) from it, µT:
// B = µ0/4π·(3(m·d̂)d̂ − m)/|d|³ (the simulator's and the paper's Eq. 3 physics).
DVec3 dipole_field_ut(const DVec3& m_am2, const DVec3& d_m);
// ∂B/∂d of the same (3×3).
DMat3 dipole_field_jacobian(const DVec3& m_am2, const DVec3& d_m);
// G(d) with B = G(d)·m: µ0/4π·(3d̂d̂ᵀ − I)/|d|³.
DMat3 dipole_moment_matrix(const DVec3& d_m);

// What the tracker is given for one sample set.
struct DipoleInput {
  double t = 0.0;
  std::uint8_t valid = 0;             // bit k: field_ut[k] is usable
  double field_ut[kMaxSensors][3] = {};  // calibrated, platform frame (µT)
  bool has_accel = false;
  double accel[3] = {0, 0, 0};        // specific force, platform frame
  // The underlying correlation fusion's magnetic heading (the fallback).
  bool fusion_valid = false;
  double fusion_heading_deg = 0.0;
  // The detector's verdict (stage 2), when it ran: the fallback uses the
  // correlation heading only while it says clean.
  bool detector_known = false;
  bool detector_disturbed = false;
};

struct DipoleResult {
  double magnetic_heading_deg = 0.0;  // [0, 360)
  double heading_sigma_deg = 0.0;
  skewmag_heading_source source = SKEWMAG_HEADING_FUSION;
  bool tracked = false;               // a near source is estimated (fields below)
  bool unobservable = false;          // source and Earth could not be separated now
  bool induced = false;               // the selected hypothesis is an induced source (m ∥ B_e)
  double source_position_m[3] = {0, 0, 0};  // platform frame
  double source_moment_am2[3] = {0, 0, 0};  // platform frame
  double dipole_at_centre_ut = 0.0;   // |D| of the selected hypothesis at the reference point
  double score = 0.0;                 // selected filter's mean normalised innovation per axis
};

class DipoleTracker {
 public:
  // ψ, ψ̇, s (3), m (3), the source's velocity v (3, the moving kind only;
  // 0 with no uncertainty for the others), then each sensor's residual
  // offset b_k (3, platform frame): uncalibrated hard iron is fixed to the
  // platform while a room-fixed source turns with it, and without b_k an
  // offset difference between two sensors looks like a gradient.
  static constexpr int kCore = 11;
  static constexpr int kVel = 8;
  static constexpr int kMaxStates = kCore + 3 * kMaxSensors;
  // Slots 0..2: a permanent source fixed in the room; 3..5: a permanent
  // source that moves (a magnet carried past); 6..8: an induced source
  // (soft iron magnetised by the Earth's field, so m = µ·B̂_e: one scalar
  // instead of three), free to move (a steel block slid in).
  static constexpr int kBank = 9;
  static constexpr int kSlotsPerKind = 3;
  enum class Kind { Fixed = 0, Moving = 1, Induced = 2 };
  static Kind kind_of(int slot) { return static_cast<Kind>(slot / kSlotsPerKind); }
  static constexpr int kGridRadii = 9;
  static constexpr int kGridDirections = 26;
  static constexpr int kGridCandidates = kGridRadii * kGridDirections + 1;  // + "no source"

  // Unaligned storage: the tracker lives inside the handle, whose alignment
  // the v1.0 ABI reported as that of double-sized members.
  // Run-time size 8 + 3n with a compile-time bound: no heap.
  using State = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::DontAlign, kMaxStates, 1>;
  using Cov = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::DontAlign, kMaxStates, kMaxStates>;

  // Positions, reference field, sensor count from validated settings
  // (positions_known). A reference_field_ut of 0 makes the tracker learn F
  // and I from the first gradient-quiet samples (docs/compensation.md).
  void configure(const Settings& s);
  void reset();
  void update(const DipoleInput& in, DipoleResult& out);

  // For tests: the grid search on one sample (platform-frame fields, tilt
  // from accel or level), best candidate's heading/position/moment.
  struct Candidate {
    double cost = 0.0;
    double heading_rad = 0.0;
    DVec3 position_p = DVec3::Zero();  // platform frame
    DVec3 moment_p = DVec3::Zero();
    bool induced = false;  // moment constrained along the Earth's field
  };
  // Writes up to `max_out` best distinct candidates, returns how many. With
  // prior_sigma_rad > 0 the heading is also held to prior_rad (the cost then
  // adds (ψ − prior)²/σ² to the residual over the measurement variance).
  // With `induced` the moment is held along the Earth's field (one scalar
  // per position: h_k = (I + κ·G_k)·e(ψ), κ = µ/F).
  int grid_search(const DipoleInput& in, Candidate* out, int max_out, double prior_rad = 0.0,
                  double prior_sigma_rad = 0.0, bool induced = false) const;

 private:
  struct Hypothesis {
    State x;
    Cov p;
    double score = 0.0;   // exponentially weighted NIS per measured axis
    int age = 0;          // updates since seeded
    double turned = 0.0;  // rad the platform turned (by this filter's ψ̇) since seeded
    bool active = false;
    Kind kind = Kind::Fixed;
  };

  bool earth_known() const { return field_ut_ > 0.0; }
  void learn_earth(const DipoleInput& in, const DMat3& c_pl);
  void seed(const DipoleInput& in, const DMat3& c_pl, bool all, int keep);
  // earth_only: the Earth-only model (no source; m stays 0).
  void predict(Hypothesis& h, double dt, bool earth_only) const;
  void correct(Hypothesis& h, const DipoleInput& in, const DMat3& c_pl, bool earth_only) const;
  void sync_earth_from(const Hypothesis& h);
  void project(Hypothesis& h) const;
  DVec3 earth_l() const;
  // The Earth's field direction in L (the induced moment's direction).
  DVec3 earth_dir_l() const { return DVec3(std::cos(incl_rad_), 0.0, std::sin(incl_rad_)); }

  int sensors_ = 3;
  int nx_ = kCore + 3 * kMaxSensors;
  DVec3 pos_[kMaxSensors];
  double r_min_ = 0.04, r_max_ = 1.0;
  double field_ut_ = 0.0, incl_rad_ = 0.0;
  bool learn_ = false;
  double learn_f_sum_ = 0.0, learn_z_sum_ = 0.0;
  int learn_n_ = 0;

  DVec3 grid_dir_[kGridDirections];
  double grid_radius_[kGridRadii] = {};

  Hypothesis bank_[kBank];
  // The Earth-only model beside the bank: the heading while no source is
  // needed (a dipole model always fits a little better, so it must beat
  // this one by a margin to be believed).
  Hypothesis earth_;
  bool use_earth_ = false;
  int selected_ = -1;
  bool started_ = false;
  double last_t_ = 0.0;
  double last_seed_t_ = 0.0;
  int bad_run_ = 0;         // consecutive updates with the selected filter's score too high
  int reseed_slot_ = 0;
  // Fallback state.
  bool have_good_ = false;
  double good_heading_deg_ = 0.0;
  double good_sigma_deg_ = 0.0;
  double good_t_ = 0.0;
  double good_rate_ = 0.0;  // rad/s, the selected filter's ψ̇ then
};

}  // namespace skewmag::fusion
