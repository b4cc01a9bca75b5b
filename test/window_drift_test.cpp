// The running window statistics do not drift: after 10^8 samples (default;
// SKEWMAG_DRIFT_SAMPLES overrides, the sanitizer presets use fewer) the
// co-moments still equal a fresh two-pass computation over the last window,
// in double and in float.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "fusion/window_stats.hpp"

using skewmag::fusion::WindowStats;

namespace {

long samples_to_run() {
  const char* env = std::getenv("SKEWMAG_DRIFT_SAMPLES");
  return env ? std::atol(env) : 100000000L;
}

template <typename S>
void check_drift(int window, double rel_tol) {
  constexpr int N = 3;
  WindowStats<S, N> w;
  std::vector<S> ring(WindowStats<S, N>::ring_bytes(window) / sizeof(S));
  w.init(window, ring.data());
  std::vector<S> hist[3][N];
  for (auto& a : hist)
    for (auto& k : a) k.assign(window, S(0));
  const long total = samples_to_run();
  uint64_t state = 88172645463325252ull;  // xorshift: cheap and reproducible
  auto rnd = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0) - 0.5;
  };
  // Fast swings, then long near-still stretches (the hard case for running
  // statistics); the signal comes from a table so the loop stays cheap.
  constexpr int kPeriod = 10007;
  std::vector<double> table(static_cast<size_t>(kPeriod) * 3 * N);
  for (int i = 0; i < kPeriod; ++i)
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) table[(i * 3 + a) * N + k] = 0.6 * std::sin(i * 0.013 * (a + 1) + k);
  for (long i = 0; i < total; ++i) {
    const bool still = (i / 5000) % 3 == 2;
    const long at = still ? (i / 5000) * 5000 : i;
    const double* base = &table[static_cast<size_t>(at % kPeriod) * 3 * N];
    S u[N][3];
    for (int k = 0; k < N; ++k)
      for (int a = 0; a < 3; ++a) {
        u[k][a] = static_cast<S>(base[a * N + k] + (still ? 1e-4 : 0.05) * rnd());
        hist[a][k][i % window] = u[k][a];
      }
    w.push(u, 0x7);
  }
  // Two-pass reference in long double over exactly the values pushed.
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i < N; ++i)
      for (int j = i; j < N; ++j) {
        long double mi = 0, mj = 0;
        for (int s = 0; s < window; ++s) {
          mi += hist[a][i][s];
          mj += hist[a][j][s];
        }
        mi /= window;
        mj /= window;
        long double c = 0, vi = 0, vj = 0;
        for (int s = 0; s < window; ++s) {
          c += (hist[a][i][s] - mi) * (hist[a][j][s] - mj);
          vi += (hist[a][i][s] - mi) * (hist[a][i][s] - mi);
          vj += (hist[a][j][s] - mj) * (hist[a][j][s] - mj);
        }
        // Relative to the window's spread (what r is computed from).
        const double scale = static_cast<double>(std::sqrt(vi * vj));
        EXPECT_NEAR(static_cast<double>(w.comoment(a, i, j)), static_cast<double>(c), rel_tol * scale)
            << "axis " << a << " pair " << i << "," << j << " after " << total;
      }
}

TEST(WindowDrift, DoubleAfterManySamples) { check_drift<double>(50, 1e-9); }
TEST(WindowDrift, FloatAfterManySamples) { check_drift<float>(50, 1e-3); }
TEST(WindowDrift, DoubleLongWindow) { check_drift<double>(256, 1e-9); }

}  // namespace
