// Heading from a platform-frame (FRD) field vector (Eq. 2), optionally
// tilt-compensated with the accelerometer's specific force.
#pragma once

#include <cmath>

namespace skewmag::fusion {

// Wraps degrees into [0, 360).
inline double wrap_deg(double deg) {
  if (deg >= 0.0 && deg < 360.0) return deg;  // what fmod would return, without it
  // atan2's west half: fmod(deg, 360) is deg there (exact), + 360 as below.
  if (deg < 0.0 && deg >= -360.0) {
    const double w = deg + 360.0;
    return w >= 360.0 ? w - 360.0 : w;
  }
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  if (w >= 360.0) w -= 360.0;  // fmod of a value just below 0 can round to 360
  return w;
}

// Magnetic heading, clockwise from north, in degrees [0, 360). With
// down = -accel/|accel| (or +z when level): east = down × B, north = east ×
// down, heading = atan2(forward·east, forward·north). For a level platform
// that is atan2(-B_y, B_x). Returns false when the field has no horizontal
// component to speak of (within 1e-6 of its norm) and leaves *out alone.
template <typename S>
bool magnetic_heading_deg(const S (&f)[3], const S* accel, double* out) {
  S d[3] = {S(0), S(0), S(1)};
  if (accel) {
    const S inv_an = S(-1) / std::sqrt(accel[0] * accel[0] + accel[1] * accel[1] + accel[2] * accel[2]);
    for (int i = 0; i < 3; ++i) d[i] = accel[i] * inv_an;
  }
  const S e[3] = {d[1] * f[2] - d[2] * f[1], d[2] * f[0] - d[0] * f[2], d[0] * f[1] - d[1] * f[0]};
  const S n0 = e[1] * d[2] - e[2] * d[1];  // (east × down)·forward
  const S fn2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  const S en2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  if (!(fn2 > S(0)) || !(en2 > S(1e-12) * fn2)) return false;
  constexpr double kDeg = 57.295779513082320876798;
  *out = wrap_deg(std::atan2(static_cast<double>(e[0]), static_cast<double>(n0)) * kDeg);
  return true;
}

}  // namespace skewmag::fusion
