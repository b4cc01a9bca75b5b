#include "fusion/dipole_tracker.hpp"

#include <Eigen/LU>
#include <cmath>
#include <utility>

#include "fusion/heading.hpp"

namespace skewmag::fusion {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kMu0Over4PiUt = 0.1;  // µ0/4π in µT·m/A

// Filter tuning (docs/compensation.md explains each figure).
constexpr double kSigmaMeasUt = 1.0;     // per axis: white noise, residual bias and scale errors
constexpr double kHeadingNoise = 0.02;   // rad/√s on ψ
constexpr double kRateNoise = 2.0;       // rad/s/√s on ψ̇ (the turntable's 90° steps)
constexpr double kPosNoiseFixed = 0.003; // m/√s: a source fixed in the room
constexpr double kPosNoiseMoving = 0.1; // m/√s: a magnet carried past (beside its velocity)
constexpr double kAccelNoiseMoving = 0.2; // m/s²/√s on its velocity (walking pace, stops at the ends)
constexpr double kVelPriorMoving = 0.5;  // m/s, σ of a new moving source's velocity
constexpr double kMomentNoiseFixed = 0.01;   // A·m²/√s
constexpr double kMomentNoiseMoving = 0.05;  // A·m²/√s
// An induced source (steel slid in at walking pace): its position wanders
// between the two permanent kinds; its moment only along B̂_e.
constexpr double kPosNoiseInduced = 0.15;    // m/√s
constexpr double kMomentNoiseInduced = 0.01; // A·m²/√s along B̂_e
constexpr double kMomentMax = 50.0;      // A·m²: beyond any hand-held magnet or nearby steel
constexpr double kScoreForget = 0.99;    // NIS average over about 1 s at 100 Hz
constexpr double kFitScore = 4.0;        // mean NIS per axis the model may reach and still be believed
constexpr int kBadRunReseed = 25;        // updates above kFitScore before the whole bank is reseeded
constexpr double kReseedPeriod = 2.0;    // s between single-slot reseeds
constexpr int kEligibleAge = 80;         // updates before a new hypothesis may be selected
// One viewpoint rarely separates (source position, heading): a wrong pair fits
// it as well as the right one. A dipole hypothesis is believed only once the
// platform has turned this much since it was seeded (its rotation samples the
// room-fixed source from several directions).
constexpr double kMinTurnRad = 90.0 * kPi / 180.0;
constexpr double kSwitchRatio = 0.8;     // hysteresis of the selection
constexpr int kMovingLevel = 1;
constexpr bool kGateOnHeld = false;          // Occam level of the moving-source half (see eff())
constexpr double kEarthMargin = 1.5;     // the Earth-only model is kept unless a dipole's score
constexpr double kEarthOffset = 0.5;     //   is below (earth − offset)/margin
constexpr double kInducedFactor = 1.0;   // the induced kind's score weight among the sources
constexpr double kMovingFactor = 2.0;    // the moving kind's
constexpr double kSigmaMaxDeg = 5.0;     // heading σ above which the estimate is not trusted
constexpr double kTrackedUt = 1.0;       // |D| at the reference point that counts as a source
constexpr double kGradientUt = 1.0;      // its field's spread over the sensors must reach this ...
constexpr double kGradientShare = 0.08;  // ... and this share of |D| (a dipole within ~35 baselines)
constexpr double kHoldGrowthDegPerS = 5.0;   // σ growth of a held heading (no gyro)
constexpr double kHoldCoastS = 1.0;      // a held heading follows the last rate this long
constexpr double kEarthTolUt = 3.0;      // Earth-only consistency for the fallback
constexpr double kEarthTolDipDeg = 4.0;
constexpr bool kEarthNeedsConsistent = true;  // the Earth-only heading only on an Earth-like field
// Without a trustworthy estimate: the correlation heading (flagged
// unobservable, σ widened) rather than a held one, which on a turning
// platform without a gyro is worse (docs/compensation.md, measured).
constexpr bool kFallbackToFusion = true;
constexpr int kLearnSamples = 100;       // quiet samples to learn F and I when unknown
constexpr double kOffsetPriorUt = 2.0;   // σ of a sensor's residual offset before any rotation
constexpr double kOffsetNoise = 0.005;   // µT/√s: the offsets' slow drift

using PHt = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, DipoleTracker::kMaxStates, 3>;

DMat3 rz_t(double psi) {  // Rz(ψ)ᵀ
  const double c = std::cos(psi), s = std::sin(psi);
  DMat3 r;
  r << c, s, 0, -s, c, 0, 0, 0, 1;
  return r;
}
DMat3 rz_t_dpsi(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  DMat3 r;
  r << -s, c, 0, -c, -s, 0, 0, 0, 0;
  return r;
}

// Level → platform from the specific force (FRD, ZYX Euler): down in the
// platform frame is (−sinθ, sinφ·cosθ, cosφ·cosθ); C_pl = (Ry(θ)·Rx(φ))ᵀ.
DMat3 tilt_from_accel(bool has_accel, const double (&a)[3]) {
  if (!has_accel) return DMat3::Identity();
  const DVec3 f(a[0], a[1], a[2]);
  const double n = f.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return DMat3::Identity();
  const DVec3 d = -f / n;
  const double theta = std::atan2(-d.x(), std::sqrt(d.y() * d.y() + d.z() * d.z()));
  const double phi = std::atan2(d.y(), d.z());
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(phi), sp = std::sin(phi);
  DMat3 ry, rx;
  ry << ct, 0, st, 0, 1, 0, -st, 0, ct;
  rx << 1, 0, 0, 0, cp, -sp, 0, sp, cp;
  return (ry * rx).transpose();
}

double wrap_pi(double a) {
  if (a >= -kPi && a < kPi) return a;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

int count_bits(std::uint8_t v) {
  int c = 0;
  for (; v; v &= static_cast<std::uint8_t>(v - 1)) ++c;
  return c;
}

bool finite_state(const DipoleTracker::State& x, const DipoleTracker::Cov& p) {
  return x.allFinite() && p.allFinite();
}

}  // namespace

DVec3 dipole_field_ut(const DVec3& m, const DVec3& d) {
  const double r2 = d.squaredNorm();
  if (!(r2 > 0.0)) return DVec3::Zero();
  const double r = std::sqrt(r2);
  const double inv3 = 1.0 / (r2 * r);
  return kMu0Over4PiUt * inv3 * (3.0 * m.dot(d) / r2 * d - m);
}

DMat3 dipole_field_jacobian(const DVec3& m, const DVec3& d) {
  const double r2 = d.squaredNorm();
  if (!(r2 > 0.0)) return DMat3::Zero();
  const double r = std::sqrt(r2);
  const double inv5 = 1.0 / (r2 * r2 * r);
  const double md = m.dot(d);
  // ∂/∂d [3(m·d)d/|d|⁵ − m/|d|³] = 3(d mᵀ + (m·d)I + m dᵀ)/|d|⁵ − 15(m·d)d dᵀ/|d|⁷
  return kMu0Over4PiUt * inv5 *
         (3.0 * (d * m.transpose() + md * DMat3::Identity() + m * d.transpose()) -
          15.0 * md / r2 * (d * d.transpose()));
}

DMat3 dipole_moment_matrix(const DVec3& d) {
  const double r2 = d.squaredNorm();
  if (!(r2 > 0.0)) return DMat3::Zero();
  const double r = std::sqrt(r2);
  return kMu0Over4PiUt / (r2 * r) * (3.0 / r2 * (d * d.transpose()) - DMat3::Identity());
}

void DipoleTracker::configure(const Settings& s) {
  sensors_ = s.sensors;
  nx_ = kCore + 3 * sensors_;
  double r_far = 0.0;
  for (int k = 0; k < kMaxSensors; ++k) {
    pos_[k] = DVec3(s.position_m[k][0], s.position_m[k][1], s.position_m[k][2]);
    if (k < sensors_) r_far = std::fmax(r_far, pos_[k].norm());
  }
  // A source closer than 2 cm outside the sensors is inside the board; the
  // dipole model is singular at a sensor.
  r_min_ = std::fmax(0.04, r_far + 0.02);
  r_max_ = std::fmax(1.0, 4.0 * r_min_);
  field_ut_ = s.reference_field_ut;
  incl_rad_ = s.reference_inclination_deg * kDeg;
  learn_ = !(field_ut_ > 0.0);
  int n = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        if (i || j || k) grid_dir_[n++] = DVec3(i, j, k).normalized();
  // Radii in geometric steps of 1.4 from r_min (0.04 … 0.59 m for our 2 cm board).
  double r = r_min_;
  for (int i = 0; i < kGridRadii; ++i, r *= 1.4) grid_radius_[i] = std::fmin(r, r_max_);
  reset();
}

void DipoleTracker::reset() {
  for (Hypothesis& h : bank_) {
    h = Hypothesis{};
    h.x.setZero(nx_);
    h.p.setZero(nx_, nx_);
  }
  earth_ = Hypothesis{};
  earth_.x.setZero(nx_);
  earth_.p.setZero(nx_, nx_);
  use_earth_ = false;
  selected_ = -1;
  started_ = false;
  last_t_ = last_seed_t_ = 0.0;
  bad_run_ = 0;
  reseed_slot_ = 0;
  have_good_ = false;
  good_heading_deg_ = good_sigma_deg_ = good_t_ = good_rate_ = 0.0;
  if (learn_) {
    field_ut_ = 0.0;
    learn_f_sum_ = learn_z_sum_ = 0.0;
    learn_n_ = 0;
  }
}

DVec3 DipoleTracker::earth_l() const {
  return DVec3(field_ut_ * std::cos(incl_rad_), 0.0, field_ut_ * std::sin(incl_rad_));
}

// Unknown reference: the mean of the Earth's horizontal and vertical
// components over samples whose sensors agree (no gradient to speak of).
void DipoleTracker::learn_earth(const DipoleInput& in, const DMat3& c_pl) {
  DVec3 mean = DVec3::Zero();
  const int nv = count_bits(in.valid);
  if (nv < 2) return;
  for (int k = 0; k < sensors_; ++k)
    if (in.valid & (1u << k)) mean += DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]);
  mean /= nv;
  double spread = 0.0;
  for (int k = 0; k < sensors_; ++k)
    if (in.valid & (1u << k))
      spread = std::fmax(spread, (DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]) - mean).norm());
  if (spread > kEarthTolUt) return;
  const DVec3 l = c_pl.transpose() * mean;
  learn_f_sum_ += std::hypot(l.x(), l.y());
  learn_z_sum_ += l.z();
  if (++learn_n_ >= kLearnSamples) {
    const double h = learn_f_sum_ / learn_n_, z = learn_z_sum_ / learn_n_;
    field_ut_ = std::hypot(h, z);
    incl_rad_ = std::atan2(z, h);
  }
}

int DipoleTracker::grid_search(const DipoleInput& in, Candidate* out, int max_out, double prior_rad,
                               double prior_sigma_rad, bool induced) const {
  const bool prior = prior_sigma_rad > 0.0;
  const double w_prior = prior ? (kSigmaMeasUt * kSigmaMeasUt) / (prior_sigma_rad * prior_sigma_rad) : 0.0;
  if (!out || max_out < 1 || !earth_known()) return 0;
  const DMat3 c_pl = tilt_from_accel(in.has_accel, in.accel);
  const DVec3 be = earth_l();
  // e(ψ) = Q(ψ)·B_e = cosψ·u1 + sinψ·u2 + u3, the same for every sensor.
  const DVec3 u1 = c_pl.col(0) * be.x(), u2 = -c_pl.col(1) * be.x(), u3 = c_pl.col(2) * be.z();
  int idx[kMaxSensors];
  DVec3 hk[kMaxSensors];
  int nv = 0;
  for (int k = 0; k < sensors_; ++k)
    if (in.valid & (1u << k)) {
      idx[nv] = k;
      hk[nv] = DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]);
      if (selected_ >= 0 && bank_[selected_].active) hk[nv] -= bank_[selected_].x.segment<3>(kCore + 3 * k);
      ++nv;
    }
  if (nv < 2) return 0;

  int found = 0;
  auto consider = [&](const Candidate& c, bool no_source) {
    for (int i = 0; i < found; ++i) {
      const bool i_none = out[i].moment_p.squaredNorm() == 0.0;
      const double dpsi = std::fabs(wrap_pi(out[i].heading_rad - c.heading_rad));
      const double ds = (out[i].position_p - c.position_p).norm();
      const bool similar = dpsi < 10.0 * kDeg && (no_source == i_none) &&
                           (no_source || ds < 0.4 * std::fmax(c.position_p.norm(), out[i].position_p.norm()));
      if (similar) {
        if (c.cost < out[i].cost) out[i] = c;
        // Keep the list sorted.
        for (int j = i; j > 0 && out[j].cost < out[j - 1].cost; --j) std::swap(out[j], out[j - 1]);
        return;
      }
    }
    int at = found;
    if (found < max_out) ++found;
    else if (c.cost >= out[found - 1].cost) return;
    else at = found - 1;
    out[at] = c;
    for (int j = at; j > 0 && out[j].cost < out[j - 1].cost; --j) std::swap(out[j], out[j - 1]);
  };

  // min over ψ of |a − cosψ·b − sinψ·c|², given the six dot products.
  auto best_heading = [&](double aa, double bb, double cc, double ab, double ac, double bc, double* psi) {
    auto f = [&](double p) {
      const double c = std::cos(p), s = std::sin(p);
      const double dp = prior ? wrap_pi(p - prior_rad) : 0.0;
      return aa + c * c * bb + s * s * cc - 2.0 * c * ab - 2.0 * s * ac + 2.0 * c * s * bc + w_prior * dp * dp;
    };
    double best = 0.0, fbest = f(0.0);
    for (int i = 1; i < 72; ++i) {
      const double p = i * 5.0 * kDeg;
      const double v = f(p);
      if (v < fbest) fbest = v, best = p;
    }
    for (int it = 0; it < 4; ++it) {  // Newton on f'(ψ) = 0
      const double c = std::cos(best), s = std::sin(best);
      const double dp = prior ? wrap_pi(best - prior_rad) : 0.0;
      const double d1 = 2.0 * (-c * s * bb + s * c * cc + s * ab - c * ac + (c * c - s * s) * bc) + 2.0 * w_prior * dp;
      const double d2 =
          2.0 * (-(c * c - s * s) * bb + (c * c - s * s) * cc + c * ab + s * ac - 4.0 * c * s * bc) + 2.0 * w_prior;
      if (!(d2 > 0.0)) break;
      const double step = std::fmax(-5.0 * kDeg, std::fmin(5.0 * kDeg, d1 / d2));
      best -= step;
    }
    const double fv = f(best);
    *psi = wrap_pi(best);
    return fv < fbest ? fv : fbest;
  };

  // No source: the Earth alone.
  {
    double aa = 0, bb = 0, cc = 0, ab = 0, ac = 0, bc = 0;
    for (int i = 0; i < nv; ++i) {
      const DVec3 a = hk[i] - u3;
      aa += a.dot(a), bb += u1.dot(u1), cc += u2.dot(u2);
      ab += a.dot(u1), ac += a.dot(u2), bc += u1.dot(u2);
    }
    Candidate c;
    c.cost = best_heading(aa, bb, cc, ab, ac, bc, &c.heading_rad);
    c.position_p = DVec3(r_max_, 0.0, 0.0);
    consider(c, true);
  }
  DMat3 g[kMaxSensors];
  if (induced) {
    // An induced moment lies along the Earth's field: m_p = κ·e(ψ), so
    // h_k = (I + κ·G_k)·e(ψ). For each (position, ψ) κ follows by scalar
    // least squares; ψ is scanned (10° steps) and refined by halving steps.
    for (int ri = 0; ri < kGridRadii; ++ri)
      for (int di = 0; di < kGridDirections; ++di) {
        const DVec3 sp = grid_radius_[ri] * grid_dir_[di];
        for (int i = 0; i < nv; ++i) g[i] = dipole_moment_matrix(pos_[idx[i]] - sp);
        auto cost_at = [&](double p, double* kappa) {
          const DVec3 e = std::cos(p) * u1 + std::sin(p) * u2 + u3;
          double aa = 0.0, num = 0.0, den = 0.0;
          for (int i = 0; i < nv; ++i) {
            const DVec3 a = hk[i] - e, ge = g[i] * e;
            aa += a.dot(a), num += ge.dot(a), den += ge.dot(ge);
          }
          *kappa = den > 0.0 ? num / den : 0.0;
          const double dp = prior ? wrap_pi(p - prior_rad) : 0.0;
          return aa - (den > 0.0 ? num * num / den : 0.0) + w_prior * dp * dp;
        };
        double kappa = 0.0, best = 0.0, fbest = cost_at(0.0, &kappa);
        for (int i = 1; i < 36; ++i) {
          double kp = 0.0;
          const double v = cost_at(i * 10.0 * kDeg, &kp);
          if (v < fbest) fbest = v, best = i * 10.0 * kDeg, kappa = kp;
        }
        for (double step = 5.0 * kDeg; step > 0.3 * kDeg; step *= 0.5)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            double kp = 0.0;
            const double v = cost_at(best + sgn * step, &kp);
            if (v < fbest) fbest = v, best += sgn * step, kappa = kp;
          }
        Candidate c;
        c.cost = fbest;
        c.heading_rad = wrap_pi(best);
        c.position_p = sp;
        c.moment_p = kappa * (std::cos(best) * u1 + std::sin(best) * u2 + u3);
        c.induced = true;
        if (!(c.moment_p.norm() <= kMomentMax) || !std::isfinite(c.cost)) continue;
        consider(c, false);
      }
    return found;
  }
  // Each candidate position (platform frame): the moment is linear, so the
  // residual lives in the complement of span(G); M·x = x − G·N⁻¹·Gᵀx.
  for (int ri = 0; ri < kGridRadii; ++ri)
    for (int di = 0; di < kGridDirections; ++di) {
      const DVec3 sp = grid_radius_[ri] * grid_dir_[di];
      DMat3 n = DMat3::Zero();
      for (int i = 0; i < nv; ++i) {
        g[i] = dipole_moment_matrix(pos_[idx[i]] - sp);
        n += g[i].transpose() * g[i];
      }
      bool invertible = false;
      DMat3 ninv;
      n.computeInverseWithCheck(ninv, invertible, 1e-12 * n.norm());
      if (!invertible) continue;
      auto project_out = [&](const DVec3* x, DVec3* mx) {
        DVec3 gtx = DVec3::Zero();
        for (int i = 0; i < nv; ++i) gtx += g[i].transpose() * x[i];
        const DVec3 w = ninv * gtx;
        for (int i = 0; i < nv; ++i) mx[i] = x[i] - g[i] * w;
      };
      DVec3 xa[kMaxSensors], xb[kMaxSensors], xc[kMaxSensors];
      DVec3 ma[kMaxSensors], mb[kMaxSensors], mc[kMaxSensors];
      for (int i = 0; i < nv; ++i) xa[i] = hk[i] - u3, xb[i] = u1, xc[i] = u2;
      project_out(xa, ma);
      project_out(xb, mb);
      project_out(xc, mc);
      double aa = 0, bb = 0, cc = 0, ab = 0, ac = 0, bc = 0;
      for (int i = 0; i < nv; ++i) {
        aa += ma[i].dot(ma[i]), bb += mb[i].dot(mb[i]), cc += mc[i].dot(mc[i]);
        ab += ma[i].dot(mb[i]), ac += ma[i].dot(mc[i]), bc += mb[i].dot(mc[i]);
      }
      Candidate c;
      c.cost = best_heading(aa, bb, cc, ab, ac, bc, &c.heading_rad);
      const double cs = std::cos(c.heading_rad), sn = std::sin(c.heading_rad);
      DVec3 gtr = DVec3::Zero();
      for (int i = 0; i < nv; ++i) gtr += g[i].transpose() * (hk[i] - cs * u1 - sn * u2 - u3);
      c.moment_p = ninv * gtr;
      c.position_p = sp;
      if (!(c.moment_p.norm() <= kMomentMax) || !std::isfinite(c.cost)) continue;
      consider(c, false);
    }
  return found;
}

void DipoleTracker::seed(const DipoleInput& in, const DMat3& c_pl, bool all, int keep) {
  constexpr int kCands = kSlotsPerKind;
  // Once running, the heading the filters predicted is the grid's prior: a
  // single sample rarely pins the heading and the source together.
  double prior = 0.0, prior_sigma = 0.0;
  if (have_good_) {
    const double since = std::fmax(0.0, in.t - good_t_);
    prior = wrap_pi((good_heading_deg_ * kDeg) + good_rate_ * std::fmin(since, kHoldCoastS));
    prior_sigma = (good_sigma_deg_ + kHoldGrowthDegPerS * since + 3.0) * kDeg;
  }
  // A single-slot reseed takes the kinds in turn (fixed, moving, induced),
  // and searches only the grid that kind needs.
  const int one_kind = all ? -1 : (reseed_slot_++ % 3);
  Candidate cand[kCands], cand_ind[kCands];
  int nc = 0, nci = 0;
  if (all || one_kind != static_cast<int>(Kind::Induced)) nc = grid_search(in, cand, kCands, prior, prior_sigma, false);
  if (all || one_kind == static_cast<int>(Kind::Induced))
    nci = grid_search(in, cand_ind, kCands, prior, prior_sigma, true);
  if (nc == 0 && nci == 0) return;
  const bool have_sel = selected_ >= 0 && bank_[selected_].active;
  // The offsets belong to the sensors, not to a hypothesis: a newcomer
  // inherits the selected filter's estimate. Copied first, since the
  // selected slot itself may be reseeded.
  const int no = 3 * sensors_;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3 * kMaxSensors, 1> off(no);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3 * kMaxSensors, 3 * kMaxSensors> off_p(no, no);
  const double omega = have_sel ? bank_[selected_].x(1) : 0.0;
  if (have_sel) {
    off = bank_[selected_].x.segment(kCore, no);
    off_p = bank_[selected_].p.block(kCore, kCore, no, no);
  } else {
    off.setZero();
    off_p.setIdentity();
    off_p *= kOffsetPriorUt * kOffsetPriorUt;
  }
  const double sel_score = have_sel ? bank_[selected_].score : 1.0;
  const DVec3 e_dir = earth_dir_l();
  auto init = [&](Hypothesis& h, const Candidate& c, Kind kind) {
    const DMat3 q = c_pl * rz_t(c.heading_rad);
    h.x.setZero(nx_);
    h.p.setZero(nx_, nx_);
    h.active = true;
    h.kind = kind;
    h.x(0) = c.heading_rad;
    h.x(1) = omega;
    h.x.segment<3>(2) = q.transpose() * c.position_p;
    h.x.segment<3>(5) = q.transpose() * c.moment_p;
    const double sd_s = 0.35 * c.position_p.norm();
    const double sd_m = 0.5 * c.moment_p.norm() + 0.05;
    h.x.segment(kCore, no) = off;
    h.p.block(kCore, kCore, no, no) = off_p;
    h.p(0, 0) = (5.0 * kDeg) * (5.0 * kDeg);
    h.p(1, 1) = 1.0;
    h.p.diagonal().segment<3>(2) = DVec3::Constant(sd_s * sd_s);
    if (kind == Kind::Moving) h.p.diagonal().segment<3>(kVel) = DVec3::Constant(kVelPriorMoving * kVelPriorMoving);
    // An induced moment's uncertainty is along B̂_e only (rank one), so the
    // EKF keeps m in that direction.
    if (kind == Kind::Induced) h.p.block<3, 3>(5, 5) = sd_m * sd_m * (e_dir * e_dir.transpose());
    else h.p.diagonal().segment<3>(5) = DVec3::Constant(sd_m * sd_m);
    // A newcomer must prove itself against the incumbents.
    h.score = have_sel ? std::fmax(1.0, sel_score) * 1.5 : 1.0;
    h.age = 0;
    h.turned = 0.0;
    project(h);
  };
  if (all) {
    for (int i = 0; i < kCands; ++i) {
      for (int k = 0; k < 3; ++k) {
        const int slot = i + k * kCands;
        if (slot == keep) continue;
        const Kind kind = static_cast<Kind>(k);
        const bool ind = kind == Kind::Induced;
        if (i < (ind ? nci : nc)) init(bank_[slot], ind ? cand_ind[i] : cand[i], kind);
        else bank_[slot].active = false;
      }
    }
    return;
  }
  // One slot of that kind: the worst unless it is the selected one, with the
  // best candidate no active hypothesis of the kind already stands for.
  const Kind kind = static_cast<Kind>(one_kind);
  const Candidate* list = kind == Kind::Induced ? cand_ind : cand;
  const int n_list = kind == Kind::Induced ? nci : nc;
  int worst = -1;
  for (int i = one_kind * kCands; i < (one_kind + 1) * kCands; ++i) {
    if (i == selected_) continue;
    if (!bank_[i].active) {
      worst = i;
      break;
    }
    if (worst < 0 || bank_[i].score > bank_[worst].score) worst = i;
  }
  if (worst < 0) return;
  for (int ci = 0; ci < n_list; ++ci) {
    const DMat3 q = c_pl * rz_t(list[ci].heading_rad);
    const DVec3 s_l = q.transpose() * list[ci].position_p;
    bool dup = false;
    for (int i = one_kind * kCands; i < (one_kind + 1) * kCands && !dup; ++i) {
      if (!bank_[i].active || i == worst) continue;
      dup = std::fabs(wrap_pi(bank_[i].x(0) - list[ci].heading_rad)) < 10.0 * kDeg &&
            (bank_[i].x.segment<3>(2) - s_l).norm() < 0.4 * s_l.norm();
    }
    if (!dup) {
      init(bank_[worst], list[ci], kind);
      return;
    }
  }
}

void DipoleTracker::sync_earth_from(const Hypothesis& h) {
  const double score = earth_.score;
  earth_ = h;
  earth_.x.segment<9>(2).setZero();
  earth_.p.middleRows<9>(2).setZero();
  earth_.p.middleCols<9>(2).setZero();
  earth_.score = score;
  earth_.active = true;
}

void DipoleTracker::predict(Hypothesis& h, double dt, bool earth_only) const {
  h.x(0) = wrap_pi(h.x(0) + h.x(1) * dt);
  // P ← F·P·Fᵀ with F = I + dt·e₀e₁ᵀ, done in place.
  Cov& p = h.p;
  p.row(0) += dt * p.row(1);
  p.col(0) += dt * p.col(1);
  const double qw = kRateNoise * kRateNoise;
  p(0, 0) += qw * dt * dt * dt / 3.0 + kHeadingNoise * kHeadingNoise * dt;
  p(0, 1) += qw * dt * dt / 2.0;
  p(1, 0) += qw * dt * dt / 2.0;
  p(1, 1) += qw * dt;
  if (!earth_only && h.kind == Kind::Moving) {
    // Constant velocity: s ← s + v·dt, P ← F·P·Fᵀ with F = I + dt·E_sv.
    h.x.segment<3>(2) += dt * h.x.segment<3>(kVel);
    p.middleRows<3>(2) += dt * p.middleRows<3>(kVel);
    p.middleCols<3>(2) += dt * p.middleCols<3>(kVel);
    for (int i = 0; i < 3; ++i) p(kVel + i, kVel + i) += kAccelNoiseMoving * kAccelNoiseMoving * dt;
  }
  if (!earth_only) {
    const double qs = h.kind == Kind::Moving ? kPosNoiseMoving : h.kind == Kind::Induced ? kPosNoiseInduced : kPosNoiseFixed;
    for (int i = 0; i < 3; ++i) p(2 + i, 2 + i) += qs * qs * dt;
    if (h.kind == Kind::Induced) {
      const DVec3 e = earth_dir_l();
      p.block<3, 3>(5, 5) += kMomentNoiseInduced * kMomentNoiseInduced * dt * (e * e.transpose());
    } else {
      const double qm = h.kind == Kind::Moving ? kMomentNoiseMoving : kMomentNoiseFixed;
      for (int i = 0; i < 3; ++i) p(5 + i, 5 + i) += qm * qm * dt;
    }
  }
  for (int i = kCore; i < nx_; ++i) p(i, i) += kOffsetNoise * kOffsetNoise * dt;
}

// Sequential EKF update, one sensor (3 axes) at a time; the sensors' noises
// are independent, so this equals the joint update up to relinearisation.
void DipoleTracker::correct(Hypothesis& h, const DipoleInput& in, const DMat3& c_pl, bool earth_only) const {
  const DVec3 be = earth_l();
  const DMat3 r = DMat3::Identity() * (kSigmaMeasUt * kSigmaMeasUt);
  double nis = 0.0;
  int axes = 0;
  for (int k = 0; k < sensors_; ++k) {
    if (!(in.valid & (1u << k))) continue;
    const double psi = h.x(0);
    const DMat3 q = c_pl * rz_t(psi);
    const DMat3 dq = c_pl * rz_t_dpsi(psi);
    const DVec3 s = h.x.segment<3>(2), m = h.x.segment<3>(5);
    const DVec3 d = q.transpose() * pos_[k] - s;
    const DVec3 bsum = earth_only ? be : DVec3(be + dipole_field_ut(m, d));
    // H is sparse: ψ, the source (s, m) and this sensor's offset only (ψ̇ and
    // the source's velocity do not enter the field), so P·Hᵀ and H·P·Hᵀ are
    // formed from those columns (about half the work of the dense product).
    Eigen::Matrix<double, 3, 1> h_psi;
    Eigen::Matrix<double, 3, 6> h_src;
    const int ok_col = kCore + 3 * k;
    if (earth_only) {
      h_psi = dq * bsum;
      h_src.setZero();
    } else {
      const DMat3 j = dipole_field_jacobian(m, d);
      h_psi = dq * bsum + q * (j * (dq.transpose() * pos_[k]));
      h_src.leftCols<3>() = -q * j;
      h_src.rightCols<3>() = q * dipole_moment_matrix(d);
    }
    const DVec3 y = DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]) - q * bsum -
                    h.x.segment<3>(ok_col);
    PHt pht(nx_, 3);
    pht.noalias() = h.p.col(0) * h_psi.transpose();
    if (!earth_only) pht.noalias() += h.p.middleCols<6>(2).lazyProduct(h_src.transpose());
    pht += h.p.middleCols<3>(ok_col);
    DMat3 sm;
    sm.noalias() = h_psi * pht.row(0);
    if (!earth_only) sm.noalias() += h_src.lazyProduct(pht.middleRows<6>(2));
    sm += pht.middleRows<3>(ok_col);
    sm = 0.5 * (sm + sm.transpose()).eval();
    sm += r;
    bool ok = false;
    DMat3 sinv;
    sm.computeInverseWithCheck(sinv, ok);
    if (!ok) continue;
    PHt kg(nx_, 3);
    kg.noalias() = pht.lazyProduct(sinv);
    nis += y.dot(sinv * y);
    axes += 3;
    h.x.noalias() += kg.lazyProduct(y);
    h.x(0) = wrap_pi(h.x(0));
    // P ← P − K·(P·Hᵀ)ᵀ, formed on the lower triangle and mirrored (symmetric by construction).
    for (int b = 0; b < nx_; ++b)
      for (int a = b; a < nx_; ++a) h.p(b, a) = h.p(a, b) -= kg.row(a).dot(pht.row(b));
  }
  if (axes > 0) h.score = kScoreForget * h.score + (1.0 - kScoreForget) * std::fmin(nis / axes, 100.0);
  if (!earth_only) project(h);
  if (!finite_state(h.x, h.p)) h.active = false;
}

// Keeps the source outside the board and inside the model's range.
void DipoleTracker::project(Hypothesis& h) const {
  DVec3 s = h.x.segment<3>(2);
  const double r = s.norm();
  if (!(r >= r_min_)) s = r > 0.0 ? DVec3(s * (r_min_ / r)) : DVec3(r_min_, 0.0, 0.0);
  else if (r > r_max_) s *= r_max_ / r;
  h.x.segment<3>(2) = s;
  if (h.kind == Kind::Induced) {
    const DVec3 e = earth_dir_l();
    h.x.segment<3>(5) = e.dot(h.x.segment<3>(5)) * e;
  }
  const double mn = h.x.segment<3>(5).norm();
  if (mn > kMomentMax) h.x.segment<3>(5) *= kMomentMax / mn;
  for (int i = 0; i < nx_; ++i)
    if (!(h.p(i, i) > 0.0)) h.p(i, i) = 1e-12;
}

void DipoleTracker::update(const DipoleInput& in, DipoleResult& out) {
  out = DipoleResult{};
  const DMat3 c_pl = tilt_from_accel(in.has_accel, in.accel);
  const int nv = count_bits(in.valid);
  double dt = started_ ? in.t - last_t_ : 0.0;
  if (!(dt > 0.0) || dt > 1.0) dt = started_ ? 0.01 : 0.0;
  last_t_ = in.t;

  auto fallback = [&](bool earth_consistent) {
    out.unobservable = true;
    if ((earth_consistent || kFallbackToFusion) && in.fusion_valid) {
      out.source = SKEWMAG_HEADING_FUSION;
      out.magnetic_heading_deg = in.fusion_heading_deg;
      out.heading_sigma_deg = earth_consistent ? (have_good_ ? std::fmax(good_sigma_deg_, 2.0) : 2.0)
                                               : std::fmin(180.0, std::fmax(good_sigma_deg_, 2.0) +
                                                                      kHoldGrowthDegPerS * (in.t - good_t_));
      return;
    }
    out.source = SKEWMAG_HEADING_HELD;
    if (have_good_) {
      // Held at the last good rate for a short while (a turning platform
      // keeps turning), then still.
      const double since = in.t - good_t_;
      const double coast = std::fmax(0.0, std::fmin(since, kHoldCoastS));
      out.magnetic_heading_deg = wrap_deg(good_heading_deg_ + good_rate_ * coast / kDeg);
      out.heading_sigma_deg = std::fmin(180.0, good_sigma_deg_ + kHoldGrowthDegPerS * since);
    } else {
      out.magnetic_heading_deg = in.fusion_valid ? in.fusion_heading_deg : 0.0;
      out.heading_sigma_deg = 180.0;
    }
  };

  // Does the mean field look like the Earth's alone (norm, dip, no spread)?
  bool earth_consistent = false;
  if (nv >= 2 && earth_known()) {
    DVec3 mean = DVec3::Zero();
    for (int k = 0; k < sensors_; ++k)
      if (in.valid & (1u << k)) mean += DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]);
    mean /= nv;
    double spread = 0.0;
    for (int k = 0; k < sensors_; ++k)
      if (in.valid & (1u << k))
        spread = std::fmax(spread, (DVec3(in.field_ut[k][0], in.field_ut[k][1], in.field_ut[k][2]) - mean).norm());
    const DVec3 l = c_pl.transpose() * mean;
    const double dip = std::atan2(l.z(), std::hypot(l.x(), l.y()));
    earth_consistent = spread < kEarthTolUt && std::fabs(l.norm() - field_ut_) < kEarthTolUt &&
                       std::fabs(dip - incl_rad_) < kEarthTolDipDeg * kDeg;
  }

  // The tracker's own test, before the detector's verdict is folded in: the
  // Earth-only claim below rests on it alone (the detector's other evidence,
  // e.g. the sensors' correlations, flags the uncalibrated clean turntable).
  const bool field_earth_like = earth_consistent;
  if (in.detector_known) earth_consistent = earth_consistent && !in.detector_disturbed;

  if (nv < 2) {
    for (int i = 0; i < kBank; ++i)
      if (bank_[i].active) predict(bank_[i], dt, false);
    if (earth_.active) predict(earth_, dt, true);
    fallback(false);
    return;
  }
  if (!earth_known()) {
    learn_earth(in, c_pl);
    fallback(true);
    return;
  }
  if (!started_) {
    seed(in, c_pl, true, -1);
    started_ = true;
    last_seed_t_ = in.t;
    // The Earth-only model starts from the correlation heading.
    earth_.x.setZero(nx_);
    earth_.p.setZero(nx_, nx_);
    earth_.x(0) = in.fusion_valid ? wrap_pi(in.fusion_heading_deg * kDeg) : bank_[0].x(0);
    earth_.p(0, 0) = (10.0 * kDeg) * (10.0 * kDeg);
    earth_.p(1, 1) = 1.0;
    for (int i = kCore; i < nx_; ++i) earth_.p(i, i) = kOffsetPriorUt * kOffsetPriorUt;
    earth_.score = 1.0;
    earth_.active = true;
  }
  for (int i = 0; i < kBank; ++i) {
    Hypothesis& h = bank_[i];
    if (!h.active) continue;
    predict(h, dt, false);
    correct(h, in, c_pl, false);
    ++h.age;
    h.turned += std::fabs(h.x(1)) * dt;
  }
  if (earth_.active) {
    predict(earth_, dt, true);
    correct(earth_, in, c_pl, true);
    ++earth_.age;
    earth_.turned += std::fabs(earth_.x(1)) * dt;
  }
  // Selection: the smallest accumulated NIS among those old enough, with
  // hysteresis so that two near-equal filters do not alternate.
  // A hypothesis whose heading contradicts the last good heading (carried at
  // its rate, its σ growing) is not eligible: a wrong (position, heading)
  // pair can fit one stretch of samples as well as the right one.
  const double since_good = std::fmax(0.0, in.t - good_t_);
  const double held_rad = wrap_pi(good_heading_deg_ * kDeg + good_rate_ * std::fmin(since_good, kHoldCoastS));
  const double held_sigma = (good_sigma_deg_ + kHoldGrowthDegPerS * since_good) * kDeg;
  auto consistent = [&](const Hypothesis& h) {
    if (!have_good_ || !kGateOnHeld) return true;
    const double tol = 3.0 * std::sqrt(held_sigma * held_sigma + h.p(0, 0)) + 5.0 * kDeg;
    return std::fabs(wrap_pi(h.x(0) - held_rad)) <= tol;
  };
  // Occam: a model with more freedom explains noise better, so a fixed
  // source must beat the Earth alone, and a moving one a fixed one, by a
  // margin (a moving source can otherwise trade its position for heading).
  auto eff = [&](int i) {
    const int level = kind_of(i) == Kind::Moving ? kMovingLevel : 1;
    return bank_[i].score * (level == 1 ? kEarthMargin : kEarthMargin * kEarthMargin) + kEarthOffset * level;
  };
  // Among the source hypotheses the scores are compared as ratios: the
  // Occam offset above is for "a source or none", and at noise-level scores
  // it would hide a factor of two between a right and a wrong (position,
  // heading) pair (a wrong one fitted at 0.15 against the right one's 0.07,
  // 45° off, in DipoleTracker.LocatesInducedDipoleAlongTheEarthsField).
  // A moving source explains noise better (its position absorbs it), so its
  // score counts more.
  auto rank = [&](int i) {
    const Kind k = kind_of(i);
    return bank_[i].score * (k == Kind::Induced ? kInducedFactor : k == Kind::Moving ? kMovingFactor : 1.0);
  };
  int best = -1;
  for (int pass = 0; pass < 2 && best < 0; ++pass)
    for (int i = 0; i < kBank; ++i) {
      const Hypothesis& h = bank_[i];
      if (!h.active || (pass == 0 && (h.age < kEligibleAge || !consistent(h)))) continue;
      if (best < 0 || rank(i) < rank(best)) best = i;
    }
  if (best >= 0) {
    if (selected_ < 0 || !bank_[selected_].active || (best != selected_ && rank(best) < kSwitchRatio * rank(selected_)))
      selected_ = best;
  } else {
    selected_ = -1;
  }

  // The Earth alone while it fits and no dipole explains the data clearly better.
  const bool earth_fits = earth_.active && earth_.score <= kFitScore;
  if (selected_ < 0) use_earth_ = earth_fits;
  else if (use_earth_) use_earth_ = earth_fits && !(eff(selected_) < kSwitchRatio * earth_.score);
  else use_earth_ = earth_fits && earth_.score <= eff(selected_);
  // While a source is needed, the Earth-only model restarts from the
  // selected filter each update (so that it does not learn the source into
  // its offsets) and its score says when the source has gone.
  if (!use_earth_ && selected_ >= 0 && bank_[selected_].active && bank_[selected_].score <= kFitScore)
    sync_earth_from(bank_[selected_]);

  const double sel_score = use_earth_ ? earth_.score : selected_ >= 0 ? bank_[selected_].score : 0.0;
  if (selected_ >= 0 && sel_score > kFitScore) ++bad_run_;
  else bad_run_ = 0;
  if (selected_ < 0 || bad_run_ > kBadRunReseed) {
    // The model broke (a source appeared, left, or jumped): fresh grid.
    seed(in, c_pl, true, selected_);
    bad_run_ = 0;
    last_seed_t_ = in.t;
  } else if (in.t - last_seed_t_ >= kReseedPeriod) {
    seed(in, c_pl, false, selected_);
    last_seed_t_ = in.t;
  }
  if (!use_earth_ && (selected_ < 0 || !bank_[selected_].active)) {
    fallback(earth_consistent);
    return;
  }

  const Hypothesis& h = use_earth_ ? earth_ : bank_[selected_];
  const double psi = h.x(0);
  const double sigma_deg = std::sqrt(h.p(0, 0)) / kDeg;
  const DMat3 q = c_pl * rz_t(psi);
  const DVec3 s = h.x.segment<3>(2), m = h.x.segment<3>(5);
  const double d0 = use_earth_ ? 0.0 : dipole_field_ut(m, -s).norm();
  out.score = h.score;
  out.dipole_at_centre_ut = d0;
  // A source is separable from the Earth only through its gradient: a far
  // (or on-axis) dipole is a uniform field, and a uniform field can be
  // explained by a wrong heading as well. Its field must differ across the
  // sensors by more than the noise and by a fair share of its field here.
  double gradient = 0.0;
  if (!use_earth_ && d0 >= kTrackedUt) {
    const DVec3 centre = dipole_field_ut(m, -s);
    for (int k = 0; k < sensors_; ++k)
      gradient = std::fmax(gradient, (dipole_field_ut(m, q.transpose() * pos_[k] - s) - centre).norm());
  }
  const bool separable = use_earth_ || d0 < kTrackedUt || gradient >= std::fmax(kGradientUt, kGradientShare * d0);
  // The Earth-only model needs the turn too: the sensors' offsets, which it
  // estimates, separate from the heading only by rotation (the corridor's
  // straight start: 10–12° off against the correlation's 3.5°).
  const bool turned_enough = h.turned >= kMinTurnRad;
  // The Earth-only model claims "no disturbance": where the field does not
  // look like the Earth's (norm, dip, spread) a disturbance it
  // cannot see is there (the corridor's weak floor dipoles: uniform over the
  // board), and its heading is no better than the correlation heading.
  // A hypothesis whose source is negligible here makes the same claim.
  const bool earth_claim_ok = !(use_earth_ || d0 < kTrackedUt) || field_earth_like || !kEarthNeedsConsistent;
  const bool fit_ok = h.score <= kFitScore && sigma_deg <= kSigmaMaxDeg && separable && turned_enough && earth_claim_ok;
  if (!fit_ok) {
    fallback(earth_consistent);
    return;
  }
  out.source = SKEWMAG_HEADING_DIPOLE;
  out.magnetic_heading_deg = wrap_deg(psi / kDeg);
  out.heading_sigma_deg = sigma_deg;
  out.induced = !use_earth_ && h.kind == Kind::Induced;
  if (d0 >= kTrackedUt) {
    out.tracked = true;
    const DVec3 sp = q * s, mp = q * m;
    for (int i = 0; i < 3; ++i) {
      out.source_position_m[i] = sp[i];
      out.source_moment_am2[i] = mp[i];
    }
  }
  have_good_ = true;
  good_heading_deg_ = out.magnetic_heading_deg;
  good_sigma_deg_ = sigma_deg;
  good_t_ = in.t;
  good_rate_ = h.x(1);
}

}  // namespace skewmag::fusion
