// What a scenario's disturbance gives a gradient method to work with
// (docs/compensation.md §7): along the simulated motion, the true disturbing
// field at each sensor's position, split into its uniform part (the mean over
// the sensors: indistinguishable from the Earth's field at one instant) and
// its non-uniform part (each sensor's departure from that mean: what the
// sensors' spacing resolves), against the sensors' white noise, and the
// heading error the uniform part alone causes.
#pragma once

#include <cstdint>
#include <string>

#include "io/geometry.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::sim {

struct GradientBudget {
  long samples = 0;
  double uniform_rms_ut = 0.0, uniform_max_ut = 0.0;        // |mean over sensors of D_k|
  double nonuniform_rms_ut = 0.0, nonuniform_max_ut = 0.0;  // rms over sensors of |D_k − mean|
  double noise_per_sensor_ut = 0.0;                         // white σ·√3: one reading's vector noise
  // Share of samples whose non-uniform part exceeds one reading's noise.
  double above_noise_fraction = 0.0;
  // Heading error (level platform) of the Earth's field plus the uniform part.
  double uniform_heading_error_rms_deg = 0.0, uniform_heading_error_max_deg = 0.0;
};

// Runs seeds seed..seed+runs−1 of `scenario` (duration_s <= 0: the scenario's
// own) on `geometry`. ERR_INVALID_ARGUMENT for an unknown scenario or runs < 1.
skewmag_status gradient_budget(const std::string& scenario, std::uint64_t seed, int runs, double duration_s,
                               const io::Geometry& geometry, GradientBudget* out);

}  // namespace skewmag::sim
