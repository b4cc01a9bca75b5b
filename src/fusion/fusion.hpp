// A fusion of any supported sensor count and scalar behind one type: picks
// the Engine<S, N> instance at run time and places it in caller memory.
#pragma once

#include <cstddef>

#include "fusion/settings.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::fusion {

struct EngineOps;

struct EngineLayout {
  std::size_t engine_size = 0;
  std::size_t engine_align = 0;
  std::size_t ring_bytes = 0;
};

class Fusion {
 public:
  // Whether this build has the engine for these (valid) settings: always,
  // unless a firmware build left it out (see fusion.cpp).
  static bool supported(const Settings& s);
  // Storage the engine for these (valid, supported) settings needs.
  static EngineLayout layout(const Settings& s);

  // Builds the engine in engine_memory (engine_size bytes, engine_align
  // aligned) with its window in ring_memory (ring_bytes, any alignment of S).
  void attach(const Settings& s, void* engine_memory, void* ring_memory);

  void set_calibration(int sensor, const Calibration& c);
  const Calibration& calibration(int sensor) const { return calibration_[sensor]; }
  void reset();
  // `in` must be validated (sensor count, finite t/accel); never fails.
  void update(const skewmag_sample_set& in, skewmag_output& out);

  const Settings& settings() const { return settings_; }
  // The latest update's output (all zero, status 0, before the first); the
  // engine keeps it, so update() copies nothing extra.
  void last_output(skewmag_output& out) const;

 private:
  void push_transform(int sensor);

  Settings settings_;
  Calibration calibration_[kMaxSensors];
  const EngineOps* ops_ = nullptr;
  void* engine_ = nullptr;
};

}  // namespace skewmag::fusion
