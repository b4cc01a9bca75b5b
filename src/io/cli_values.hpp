// Option values as the command-line programs (the `skewmag` CLI,
// skewmag-dds-pub/-sub) read them: the whole text must be the value, and it
// must lie in the stated range, else the program says which option was bad
// instead of running on a silent 0. Header-only: tooling, not the library.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>

namespace skewmag::io {

// A finite number in [lo, hi].
inline bool parse_double(const char* s, double lo, double hi, double* v) {
  char* end = nullptr;
  const double x = std::strtod(s, &end);
  if (end == s || *end || !std::isfinite(x) || x < lo || x > hi) return false;
  *v = x;
  return true;
}

// An integer in [lo, hi]; base as strtol (0: decimal, 0x.. hex, 0.. octal).
inline bool parse_long(const char* s, long lo, long hi, long* v, int base = 10) {
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(s, &end, base);
  if (end == s || *end || errno || x < lo || x > hi) return false;
  *v = x;
  return true;
}

// Three 7-bit I²C addresses "A,B,C", each decimal or 0x-hex (--addr).
inline bool parse_i2c_addrs(const char* s, std::uint8_t out[3]) {
  std::uint8_t a[3];
  char* end = nullptr;
  for (int k = 0; k < 3; ++k) {
    errno = 0;
    const long v = std::strtol(s, &end, 0);
    if (end == s || errno || v < 0 || v > 0x7F) return false;
    a[k] = static_cast<std::uint8_t>(v);
    if (k < 2) {
      if (*end != ',') return false;
      s = end + 1;
    }
  }
  if (*end != '\0') return false;
  for (int k = 0; k < 3; ++k) out[k] = a[k];
  return true;
}

}  // namespace skewmag::io
