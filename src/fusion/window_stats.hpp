// Sliding-window means and centred co-moments of the 3·N normalised axis
// series, O(1) per sample whatever the window length λ is.
//
// Centred updates (Welford, extended to a sliding window): replacing the
// oldest sample o by the new one v, with d = v - o and μ' = μ + d/λ,
//     C'_ij = C_ij + d_i·(v_j - μ'_j) + (o_i - μ_i)·d_j,
// which costs what raw running sums cost but rounds relative to the window's
// own spread, not to the field's magnitude, so r stays accurate to a few ulps
// even when the window's variance is tiny.
//
// Drift: every replace rounds. A second, "fresh" accumulator only ever adds
// (plain Welford) and restarts every λ samples; when it has seen exactly λ
// samples it holds the current window without a single downdate and replaces
// the running one. The running statistics are therefore never more than λ
// updates away from a freshly computed state, however long the stream.
//
// Cancellation: a downdate rounds relative to the terms it removes, so when
// a large excursion leaves the window the running variance falls far below
// its recent peak and keeps an absolute error ~ε·peak. When a series'
// variance drops below kDowndateLoss · its peak since the last exact state
// (2^-6 in float), the window is recomputed two-pass from the ring at once
// rather than at the next rebase: in float such a window otherwise carried r
// errors of ~1e-3 on quiet axes for up to λ samples. This costs O(λ) on those
// updates only, at most once per excursion. Double would need a drop of 2^35
// within λ samples, which the rebase covers, so the check (9 compares per
// update) is compiled for float only.
//
// Tiny windows (λ <= kExactWindow) are recomputed two-pass from the ring at
// every sample instead: an incremental update rounds relative to the
// previous window's spread, and with two or three samples the new spread can
// be orders of magnitude smaller (λ = 2 makes every r exactly ±1, which only
// an exact computation reproduces). The cost is bounded by kExactWindow, so it
// is still O(1).
//
// An invalid sample is stored as the sensor's last valid value, so the ring
// always has a value; a sensor is "ready" (its statistics meaningful) only once
// λ valid samples in a row have pushed every stand-in out of the window.
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>

namespace skewmag::fusion {

template <typename S, int N>
class WindowStats {
 public:
  static constexpr int kPairs = N * (N + 1) / 2;
  static constexpr int kExactWindow = 4;
  static constexpr S kDowndateLoss = S(131072) * std::numeric_limits<S>::epsilon();
  static constexpr bool kGuardDowndates = std::numeric_limits<S>::digits <= 24;
  static constexpr int pair_index(int i, int j) {  // i <= j
    return i * N - i * (i - 1) / 2 + (j - i);
  }
  // Caller memory for the ring of λ·N·3 values.
  static constexpr std::size_t ring_bytes(int window) {
    return static_cast<std::size_t>(window) * N * 3 * sizeof(S);
  }

  void init(int window, void* ring) {
    window_ = window;
    inv_window_ = S(1) / static_cast<S>(window);
    values_ = static_cast<S*>(ring);
    reset();
  }

  void reset() {
    head_ = 0;
    count_ = 0;
    std::memset(&running_, 0, sizeof running_);
    std::memset(&fresh_, 0, sizeof fresh_);
    std::memset(last_valid_, 0, sizeof last_valid_);
    std::memset(peak_, 0, sizeof peak_);
    for (int k = 0; k < N; ++k) dirty_[k] = window_;
  }

  // u[k][a]: normalised platform-frame axis value; bit k of valid_mask says
  // whether sensor k has a sample in this set.
  void push(const S (&u)[N][3], std::uint8_t valid_mask) {
    S v[3][N];
    for (int k = 0; k < N; ++k) {
      const bool ok = valid_mask & (1u << k);
      for (int a = 0; a < 3; ++a) {
        if (ok) last_valid_[a][k] = u[k][a];
        v[a][k] = last_valid_[a][k];
      }
      if (ok) {
        if (dirty_[k] > 0) --dirty_[k];
      } else {
        dirty_[k] = window_;
      }
    }
    S* slot = values_ + static_cast<std::size_t>(head_) * N * 3;
    if (count_ == window_) {
      replace(running_, slot, v);
    } else {
      add(running_, v);
    }
    add(fresh_, v);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) slot[a * N + k] = v[a][k];
    head_ = head_ + 1 == window_ ? 0 : head_ + 1;
    if (count_ < window_) ++count_;
    if (fresh_.n == window_) {
      running_ = fresh_;
      std::memset(&fresh_, 0, sizeof fresh_);
      if constexpr (kGuardDowndates) set_peaks();
    } else if constexpr (kGuardDowndates) {
      if (count_ == window_ && window_ > kExactWindow && downdates_lost_precision()) {
        recompute(running_);
        set_peaks();
      }
    }
    if (window_ <= kExactWindow && count_ == window_) recompute(running_);
  }

  // Sensor k has λ valid samples in the window.
  bool ready(int k) const { return dirty_[k] == 0; }
  int window() const { return window_; }

  // Centred co-moment Σ(x_i - x̄_i)(x_j - x̄_j) over the window on axis a;
  // meaningful when both sensors are ready.
  S comoment(int a, int i, int j) const {
    return i <= j ? running_.c[a][pair_index(i, j)] : running_.c[a][pair_index(j, i)];
  }

 private:
  struct Acc {
    int n;
    S mean[3][N];
    S c[3][kPairs];
  };

  // Both updates below work on local copies of the 3·N series values and
  // write the accumulator back once: through `acc` and the ring pointer the
  // compiler cannot rule out aliasing, and would otherwise reload every value
  // after every store.

  // Welford: one more sample.
  static void add(Acc& acc, const S (&v)[3][N]) {
    const S inv = S(1) / static_cast<S>(acc.n + 1);
    S mean[3][N], before[3][N], after[3][N];
    std::memcpy(mean, acc.mean, sizeof mean);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) {
        before[a][k] = v[a][k] - mean[a][k];
        mean[a][k] += before[a][k] * inv;
        after[a][k] = v[a][k] - mean[a][k];
      }
    std::memcpy(acc.mean, mean, sizeof mean);
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < N; ++i)
        for (int j = i; j < N; ++j) acc.c[a][pair_index(i, j)] += before[a][i] * after[a][j];
    ++acc.n;
  }

  // The sliding replace above, oldest sample `slot` out, v in.
  void replace(Acc& acc, const S* slot, const S (&v)[3][N]) const {
    const S inv = inv_window_;
    S o[3][N], mean[3][N], d[3][N], old_dev[3][N], new_dev[3][N];
    std::memcpy(o, slot, sizeof o);
    std::memcpy(mean, acc.mean, sizeof mean);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) {
        d[a][k] = v[a][k] - o[a][k];
        old_dev[a][k] = o[a][k] - mean[a][k];
        mean[a][k] += d[a][k] * inv;
        new_dev[a][k] = v[a][k] - mean[a][k];
      }
    std::memcpy(acc.mean, mean, sizeof mean);
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < N; ++i)
        for (int j = i; j < N; ++j)
          acc.c[a][pair_index(i, j)] += d[a][i] * new_dev[a][j] + old_dev[a][i] * d[a][j];
  }

  // Tracks each series' variance peak since the running state was last
  // exact; true when one has fallen below kDowndateLoss of it.
  bool downdates_lost_precision() {
    bool lost = false;
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) {
        const S var = running_.c[a][pair_index(k, k)];
        S& peak = peak_[a][k];
        peak = var > peak ? var : peak;
        lost |= var < kDowndateLoss * peak;
      }
    return lost;
  }
  void set_peaks() {
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < N; ++k) peak_[a][k] = running_.c[a][pair_index(k, k)];
  }

  // Two-pass over the ring (the whole window).
  void recompute(Acc& acc) const {
    const S inv = S(1) / static_cast<S>(window_);
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < N; ++k) {
        S sum = S(0);
        for (int w = 0; w < window_; ++w) sum += values_[(static_cast<std::size_t>(w) * 3 + a) * N + k];
        acc.mean[a][k] = sum * inv;
      }
      for (int p = 0; p < kPairs; ++p) acc.c[a][p] = S(0);
      for (int w = 0; w < window_; ++w) {
        const S* x = values_ + (static_cast<std::size_t>(w) * 3 + a) * N;
        S dev[N];
        for (int k = 0; k < N; ++k) dev[k] = x[k] - acc.mean[a][k];
        for (int i = 0; i < N; ++i)
          for (int j = i; j < N; ++j) acc.c[a][pair_index(i, j)] += dev[i] * dev[j];
      }
    }
  }

  Acc running_;
  Acc fresh_;
  S last_valid_[3][N];
  S peak_[3][N];
  S* values_ = nullptr;
  int window_ = 0;
  S inv_window_ = S(0);
  int head_ = 0;
  int count_ = 0;
  int dirty_[N];
};

}  // namespace skewmag::fusion
