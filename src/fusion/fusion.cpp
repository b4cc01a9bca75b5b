#include "fusion/fusion.hpp"

#include <cmath>
#include <new>
#include <type_traits>

#include "fusion/engine.hpp"
#include "fusion/heading.hpp"

namespace skewmag::fusion {

struct EngineOps {
  std::size_t size;
  std::size_t align;
  std::size_t (*ring_bytes)(const Settings&);
  void* (*construct)(void* memory, const Settings&, void* ring);
  void (*set_transform)(void*, int, const double (&)[3][3], const double (&)[3]);
  void (*reset)(void*);
  void (*update)(void*, const skewmag_sample_set&, skewmag_output&);
  void (*last_output)(const void*, skewmag_output&);
};

namespace {

template <typename S, int N>
constexpr EngineOps make_ops() {
  using E = Engine<S, N>;
  return EngineOps{
      sizeof(E),
      alignof(E),
      [](const Settings& s) { return E::ring_bytes(s); },
      [](void* memory, const Settings& s, void* ring) -> void* {
        E* e = new (memory) E;
        e->init(s, ring);
        return e;
      },
      [](void* e, int k, const double (&a)[3][3], const double (&h)[3]) {
        static_cast<E*>(e)->set_transform(k, a, h);
      },
      [](void* e) { static_cast<E*>(e)->reset(); },
      [](void* e, const skewmag_sample_set& in, skewmag_output& out) {
        static_cast<E*>(e)->update(in, out);
      },
      [](const void* e, skewmag_output& out) { static_cast<const E*>(e)->last_output(out); },
  };
}

// A firmware image compiles only the engine it runs (each Engine<S, N> is a
// few KiB of flash; double is soft-float on a Cortex-M4F):
// SKEWMAG_ENGINE_FLOAT_ONLY and SKEWMAG_ENGINE_SENSORS=n leave the others out,
// and the C API refuses their configurations with ERR_UNSUPPORTED.
template <typename S, int N>
constexpr bool engine_built() {
#ifdef SKEWMAG_ENGINE_FLOAT_ONLY
  if (!std::is_same<S, float>::value) return false;
#endif
#ifdef SKEWMAG_ENGINE_SENSORS
  if (N != SKEWMAG_ENGINE_SENSORS) return false;
#endif
  return true;
}

template <typename S, int N>
constexpr EngineOps ops_if_built() {
  if constexpr (engine_built<S, N>()) return make_ops<S, N>();
  else return EngineOps{};
}

template <typename S>
constexpr EngineOps kOps[kMaxSensors + 1] = {
    {}, {}, ops_if_built<S, 2>(), ops_if_built<S, 3>(), ops_if_built<S, 4>(),
    ops_if_built<S, 5>(), ops_if_built<S, 6>(), ops_if_built<S, 7>(), ops_if_built<S, 8>()};

const EngineOps* ops_for(const Settings& s) {
  return s.use_float ? &kOps<float>[s.sensors] : &kOps<double>[s.sensors];
}

}  // namespace

// The firmware's SKEWMAG_NO_STAGES leaves every stage after the engine out.
#if defined(SKEWMAG_NO_STAGES) && !defined(SKEWMAG_NO_DIPOLE_TRACKER)
#define SKEWMAG_NO_DIPOLE_TRACKER
#endif
// A firmware image may leave the dipole tracker out (SKEWMAG_NO_DIPOLE_TRACKER:
// it is most of the flash); METHOD_DIPOLE is then ERR_UNSUPPORTED.
bool Fusion::supported(const Settings& s) {
#ifdef SKEWMAG_NO_DIPOLE_TRACKER
  if (s.method == Method::Dipole) return false;
#endif
  return ops_for(s)->size != 0;
}

EngineLayout Fusion::layout(const Settings& s) {
  const EngineOps* ops = ops_for(s);
  EngineLayout l{ops->size, ops->align, ops->ring_bytes(s)};
#ifndef SKEWMAG_NO_DIPOLE_TRACKER
  if (s.method == Method::Dipole) {
    l.dipole_size = sizeof(DipoleTracker);
    l.dipole_align = alignof(DipoleTracker);
  }
#endif
  return l;
}

void Fusion::attach(const Settings& s, void* engine_memory, void* ring_memory, void* dipole_memory) {
  settings_ = s;
  for (auto& c : calibration_) c = Calibration{};
  ops_ = ops_for(s);
  engine_ = ops_->construct(engine_memory, s, ring_memory);
  for (int k = 0; k < s.sensors; ++k) push_transform(k);
#ifndef SKEWMAG_NO_STAGES
  detector_.init(s);
#endif
  dipole_ = nullptr;
#ifndef SKEWMAG_NO_DIPOLE_TRACKER
  if (s.method == Method::Dipole) {
    dipole_ = new (dipole_memory) DipoleTracker;
    dipole_->configure(s);
  }
#else
  (void)dipole_memory;
#endif
  dipole_result_ = DipoleResult{};
  detection_ = DetectorResult{};
#ifndef SKEWMAG_NO_STAGES
  gyro_.configure(s);
#endif
}

void Fusion::set_calibration(int sensor, const Calibration& c) {
  calibration_[sensor] = c;
  push_transform(sensor);
}

// A = mounting · misalignment · soft_iron, composed once in double.
void Fusion::push_transform(int k) {
  const Calibration& c = calibration_[k];
  double ms[3][3];
  double a[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      ms[i][j] = 0.0;
      for (int l = 0; l < 3; ++l) ms[i][j] += c.misalignment[i][l] * c.soft_iron[l][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      a[i][j] = 0.0;
      for (int l = 0; l < 3; ++l) a[i][j] += settings_.mounting[k][i][l] * ms[l][j];
    }
  for (int i = 0; i < 3; ++i) {
    h_[k][i] = c.hard_iron[i];
    for (int j = 0; j < 3; ++j) a_[k][i][j] = a[i][j];
  }
  ops_->set_transform(engine_, k, a, c.hard_iron);
}

void Fusion::reset() {
  ops_->reset(engine_);
  sigma_deg_ = last_good_sigma_deg_ = last_good_t_ = 0.0;
#ifndef SKEWMAG_NO_STAGES
  detector_.reset();
#endif
#ifndef SKEWMAG_NO_DIPOLE_TRACKER
  if (dipole_) dipole_->reset();
#endif
  dipole_result_ = DipoleResult{};
  detection_ = DetectorResult{};
#ifndef SKEWMAG_NO_STAGES
  gyro_.reset();
#endif
}

// The engine decided which readings are valid (valid_mask); the same
// readings in double for the stages after it.
void Fusion::platform_fields(const skewmag_sample_set& in, std::uint32_t valid_mask) {
  for (int k = 0; k < settings_.sensors; ++k) {
    double* b = platform_ut_[k];
    if (!(valid_mask & (1u << k))) {
      b[0] = b[1] = b[2] = 0.0;
      continue;
    }
    const double d[3] = {in.field_ut[k][0] - h_[k][0], in.field_ut[k][1] - h_[k][1],
                         in.field_ut[k][2] - h_[k][2]};
    for (int i = 0; i < 3; ++i) b[i] = a_[k][i][0] * d[0] + a_[k][i][1] * d[1] + a_[k][i][2] * d[2];
  }
}

void Fusion::write_detection(skewmag_output& out) const {
  out.disturbance_score = detection_.score;
  for (int i = 0; i < SKEWMAG_EVIDENCE_COUNT; ++i) out.evidence[i] = detection_.evidence[i];
  out.evidence_mask = detection_.evidence_mask;
  out.evidence_gyro = detection_.evidence_gyro;
  if (detection_.disturbed) out.status |= SKEWMAG_OUT_DISTURBED;
}

void Fusion::write_dipole(skewmag_output& out) const {
  if (settings_.method != Method::Dipole) return;
  const DipoleResult& r = dipole_result_;
  out.magnetic_heading_deg = r.magnetic_heading_deg;
  out.heading_deg = wrap_deg(r.magnetic_heading_deg + settings_.declination_deg);
  out.heading_sigma_deg = r.heading_sigma_deg;
  out.heading_source = r.source;
  if (r.source == SKEWMAG_HEADING_HELD) {
    out.status &= ~SKEWMAG_OUT_HEADING_VALID;
    out.status |= SKEWMAG_OUT_HEADING_HELD;
  }
  if (r.unobservable) out.status |= SKEWMAG_OUT_UNOBSERVABLE;
  if (r.tracked) {
    out.status |= SKEWMAG_OUT_SOURCE_TRACKED;
    for (int i = 0; i < 3; ++i) {
      out.source_position_m[i] = r.source_position_m[i];
      out.source_moment_am2[i] = r.source_moment_am2[i];
    }
  }
}

void Fusion::update(const skewmag_sample_set& in, skewmag_output& out) {
  // (1) the engine: calibration, the configured method, heading.
  ops_->update(engine_, in, out);

#ifndef SKEWMAG_NO_STAGES
  // The stages after the engine work on µT in double; without them (detection
  // off, no dipole) the paper's method costs what the engine costs.
  if (settings_.detection || dipole_) platform_fields(in, out.valid_mask);

  // (2) the detector: evidence, score, SKEWMAG_OUT_DISTURBED.
  DetectorInput di;
  di.field_ut = platform_ut_;
  di.valid_mask = out.valid_mask;
  di.accel = in.has_accel ? in.accel : nullptr;
  di.joint_correlation = out.joint_correlation;
  di.used_mask = out.used_mask;
  di.engine_status = out.status;
  di.direction = out.direction;
  di.t = in.t;
  di.gyro = in.has_gyro ? in.gyro_rad_s : nullptr;
  detector_.update(di, detection_);
  write_detection(out);

  // (3) the dipole tracker: heading and near source estimated together.
#ifndef SKEWMAG_NO_DIPOLE_TRACKER
  if (dipole_) {
    DipoleInput d;
    d.t = in.t;
    d.valid = static_cast<std::uint8_t>(out.valid_mask);
    for (int k = 0; k < settings_.sensors; ++k)
      for (int i = 0; i < 3; ++i) d.field_ut[k][i] = platform_ut_[k][i];
    d.has_accel = in.has_accel != 0;
    for (int i = 0; i < 3; ++i) d.accel[i] = in.accel[i];
    d.fusion_valid = (out.status & SKEWMAG_OUT_HEADING_VALID) != 0;
    d.fusion_heading_deg = out.magnetic_heading_deg;
    d.detector_known = settings_.detection;
    d.detector_disturbed = detection_.disturbed;
    dipole_->update(d, dipole_result_);
    write_dipole(out);
  }
#endif

  // (4) gyroscope aiding: propagates through what (2) and (3) flagged,
  // weighing the fused heading by the σ stage (5) gives it (the tracker's
  // fallback to that heading states a held σ instead).
  const bool fused_valid = (out.status & SKEWMAG_OUT_HEADING_VALID) && in.has_gyro && settings_.gyro_aiding;
  gyro_.update(in, out, fused_valid ? fused_sigma_deg(in, out) : 0.0);
  // (5) a heading σ for the methods that give none.
  fusion_sigma(in, out);
#endif
}

#ifndef SKEWMAG_NO_STAGES
// Per-axis white noise of one calibrated sensor, µT (the AK8963's 0.15 µT LSB
// and the chip's noise, docs/simulator.md); the heading σ rate while held.
constexpr double kSensorNoiseUt = 0.5;
constexpr double kHeldSigmaGrowthDps = 1.0;
constexpr double kMaxSigmaDeg = 180.0;

// The raw, Kalman and correlation methods (and the dipole tracker's fallback
// when it left σ at 0) get a 1σ from what the sample set itself shows: the
// fused field's noise over its horizontal part, the sensors' disagreement in
// direction (a near source), and — with a reference intensity — the norm's
// departure from it as a bound on a uniform disturbance's bias. While no
// heading can be computed, the last σ grows.
void Fusion::fusion_sigma(const skewmag_sample_set& in, skewmag_output& out) {
  if (out.heading_sigma_deg > 0.0) {  // a stage gave one
    sigma_deg_ = 0.0;
    return;
  }
  const bool valid = (out.status & SKEWMAG_OUT_HEADING_VALID) && !(out.status & SKEWMAG_OUT_HEADING_HELD);
  if (!valid) {
    const double grown = last_good_sigma_deg_ > 0.0
                             ? last_good_sigma_deg_ + kHeldSigmaGrowthDps * std::fabs(in.t - last_good_t_)
                             : kMaxSigmaDeg;
    sigma_deg_ = std::fmin(grown, kMaxSigmaDeg);
    out.heading_sigma_deg = sigma_deg_;
    return;
  }
  sigma_deg_ = fused_sigma_deg(in, out);
  last_good_sigma_deg_ = sigma_deg_;
  last_good_t_ = in.t;
  out.heading_sigma_deg = sigma_deg_;
}

// The σ of the engine's heading when valid (what fusion_sigma reports).
double Fusion::fused_sigma_deg(const skewmag_sample_set& in, const skewmag_output& out) const {
  // The vertical: gravity when given, else the platform's z axis.
  double down[3] = {0.0, 0.0, 1.0};
  if (in.has_accel) {
    const double a = std::sqrt(in.accel[0] * in.accel[0] + in.accel[1] * in.accel[1] + in.accel[2] * in.accel[2]);
    for (int i = 0; i < 3; ++i) down[i] = -in.accel[i] / a;
  }
  auto horizontal = [&](const double* b, double* h) {
    const double v = b[0] * down[0] + b[1] * down[1] + b[2] * down[2];
    for (int i = 0; i < 3; ++i) h[i] = b[i] - v * down[i];
    return std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  };
  double hf[3];
  const double bh = horizontal(out.field_ut, hf);
  int used = 0;
  for (int k = 0; k < settings_.sensors; ++k) used += (out.used_mask >> k) & 1u;
  if (!(bh > 1e-6) || used == 0) {
    return kMaxSigmaDeg;
  }
  const double noise = kSensorNoiseUt / std::sqrt(static_cast<double>(used)) / bh;  // rad
  double spread2 = 0.0;  // mean squared angle between a sensor's and the fused horizontal field
  int spread_n = 0;
  if (settings_.detection || dipole_) {  // platform_ut_ holds this update's fields
    for (int k = 0; k < settings_.sensors; ++k) {
      if (!((out.used_mask >> k) & 1u)) continue;
      double hk[3];
      if (!(horizontal(platform_ut_[k], hk) > 1e-6)) continue;
      const double c[3] = {hk[1] * hf[2] - hk[2] * hf[1], hk[2] * hf[0] - hk[0] * hf[2],
                           hk[0] * hf[1] - hk[1] * hf[0]};
      const double cross = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
      const double dot = hk[0] * hf[0] + hk[1] * hf[1] + hk[2] * hf[2];
      const double ang = std::atan2(cross, dot);
      spread2 += ang * ang;
      ++spread_n;
    }
    if (spread_n > 1) spread2 /= spread_n - 1;  // the fused field is their mean
    else spread2 = 0.0;
  }
  double bias = 0.0;
  if (settings_.reference_field_ut > 0.0) {
    const double norm = std::sqrt(out.field_ut[0] * out.field_ut[0] + out.field_ut[1] * out.field_ut[1] +
                                  out.field_ut[2] * out.field_ut[2]);
    bias = std::fabs(norm - settings_.reference_field_ut) / bh;
  }
  const double rad = std::sqrt(noise * noise + spread2 + bias * bias);
  const double deg = std::fmin(rad * (180.0 / 3.14159265358979323846), kMaxSigmaDeg);
  return std::isfinite(deg) ? deg : kMaxSigmaDeg;
}
#endif  // SKEWMAG_NO_STAGES

void Fusion::last_output(skewmag_output& out) const {
  ops_->last_output(engine_, out);
  write_detection(out);
  write_dipole(out);
#ifndef SKEWMAG_NO_STAGES
  gyro_.apply_last(out);
#endif
  if (sigma_deg_ > 0.0) out.heading_sigma_deg = sigma_deg_;
}

}  // namespace skewmag::fusion
