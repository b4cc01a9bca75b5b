// A fusion of any supported sensor count and scalar behind one type: picks
// the Engine<S, N> instance at run time and places it in caller memory.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/detector.hpp"
#include "fusion/dipole_tracker.hpp"
#include "fusion/gyro_aiding.hpp"
#include "fusion/settings.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::fusion {

struct EngineOps;

struct EngineLayout {
  std::size_t engine_size = 0;
  std::size_t engine_align = 0;
  std::size_t ring_bytes = 0;
  // METHOD_DIPOLE's tracker (a bank of filters, tens of KiB): only in the
  // handles that run it, so the other methods stay window + a constant.
  std::size_t dipole_size = 0;
  std::size_t dipole_align = 1;
};

class Fusion {
 public:
  // Whether this build has the engine for these (valid) settings: always,
  // unless a firmware build left it out (see fusion.cpp).
  static bool supported(const Settings& s);
  // Storage the engine for these (valid, supported) settings needs.
  static EngineLayout layout(const Settings& s);

  // Builds the engine in engine_memory (engine_size bytes, engine_align
  // aligned) with its window in ring_memory (ring_bytes, any alignment of S),
  // and the dipole tracker in dipole_memory (dipole_size bytes, dipole_align
  // aligned; nullptr when dipole_size is 0).
  void attach(const Settings& s, void* engine_memory, void* ring_memory, void* dipole_memory);

  void set_calibration(int sensor, const Calibration& c);
  const Calibration& calibration(int sensor) const { return calibration_[sensor]; }
  void reset();
  // `in` must be validated (sensor count, finite t/accel); never fails.
  void update(const skewmag_sample_set& in, skewmag_output& out);

  const Settings& settings() const { return settings_; }
  // The latest update's output (all zero, status 0, before the first); the
  // engine keeps its part, the later stages theirs.
  void last_output(skewmag_output& out) const;

  // Sensor k's calibrated platform-frame field of the latest update, µT, in
  // double (the engine keeps only normalised vectors in S); valid where the
  // latest output's valid_mask says so. For the stages after the engine.
  const double (&platform_field_ut() const)[kMaxSensors][3] { return platform_ut_; }
  const DetectorResult& detection() const { return detection_; }

 private:
  void push_transform(int sensor);
  void platform_fields(const skewmag_sample_set& in, std::uint32_t valid_mask);
  void write_detection(skewmag_output& out) const;
  void write_dipole(skewmag_output& out) const;
  void fusion_sigma(const skewmag_sample_set& in, skewmag_output& out);
  double fused_sigma_deg(const skewmag_sample_set& in, const skewmag_output& out) const;

  Settings settings_;
  Calibration calibration_[kMaxSensors];
  const EngineOps* ops_ = nullptr;
  void* engine_ = nullptr;
#ifndef SKEWMAG_NO_STAGES
  GyroAiding gyro_;  // stage 4
#endif
  // A = mounting · misalignment · soft_iron and the hard iron, in double.
  double a_[kMaxSensors][3][3] = {};
  double h_[kMaxSensors][3] = {};
  double platform_ut_[kMaxSensors][3] = {};
#ifndef SKEWMAG_NO_STAGES
  Detector detector_;
#endif
  DipoleTracker* dipole_ = nullptr;  // stage 3, METHOD_DIPOLE only (in the handle block)
  DipoleResult dipole_result_;
  DetectorResult detection_;
  // Stage (5): the heading σ of the methods that give none themselves.
  double sigma_deg_ = 0.0;        // the latest update's, for last_output
  double last_good_sigma_deg_ = 0.0;
  double last_good_t_ = 0.0;
};

}  // namespace skewmag::fusion
