// Sliding-window first and second moments of the 3·N normalised axis series,
// O(1) per sample whatever the window length λ is.
//
// Running sums over a ring buffer drift: every add/subtract pair rounds. We
// bound the drift by keeping a second, "fresh" accumulator that only ever adds
// and restarts every λ samples; when it has seen exactly λ samples it holds
// the window's sums without a single subtraction and replaces the running one.
// So the running sums are never more than λ add/subtract pairs away from an
// exact sum, however long the stream. Each accumulator also subtracts an
// anchor (a recent sample) before summing, so the sums of squares do not
// cancel catastrophically when the window's variance is small.
#pragma once

#include <cstdint>
#include <cstring>

namespace skewmag::fusion {

template <typename S, int N>
class WindowStats {
 public:
  static constexpr int kPairs = N * (N + 1) / 2;
  static constexpr int pair_index(int i, int j) {  // i <= j
    return i * N - i * (i - 1) / 2 + (j - i);
  }
  // Caller memory for the ring: values then one validity byte per slot.
  static constexpr std::size_t ring_bytes(int window) {
    return static_cast<std::size_t>(window) * (N * 3 * sizeof(S) + 1);
  }

  void init(int window, void* ring) {
    window_ = window;
    values_ = static_cast<S*>(ring);
    valid_ = reinterpret_cast<std::uint8_t*>(values_ + static_cast<std::size_t>(window) * N * 3);
    reset();
  }

  void reset() {
    head_ = 0;
    count_ = 0;
    fresh_count_ = 0;
    clear(running_);
    clear(fresh_);
    for (int k = 0; k < N; ++k) dirty_[k] = window_;
    std::memset(valid_, 0, static_cast<std::size_t>(window_));
  }

  // u[k][a]: normalised platform-frame axis value; bit k of valid_mask says
  // whether sensor k has a sample in this set (invalid entries are ignored).
  void push(const S (&u)[N][3], std::uint8_t valid_mask) {
    S* slot = values_ + static_cast<std::size_t>(head_) * N * 3;
    if (count_ == window_) remove(running_, slot, valid_[head_]);
    if (fresh_count_ == 0) set_anchor(fresh_, u, valid_mask);
    if (count_ == 0) set_anchor(running_, u, valid_mask);
    add(running_, u, valid_mask);
    add(fresh_, u, valid_mask);
    for (int k = 0; k < N; ++k) {
      for (int a = 0; a < 3; ++a) slot[k * 3 + a] = u[k][a];
      if (valid_mask & (1u << k)) {
        if (dirty_[k] > 0) --dirty_[k];
      } else {
        dirty_[k] = window_;
      }
    }
    valid_[head_] = valid_mask;
    head_ = head_ + 1 == window_ ? 0 : head_ + 1;
    if (count_ < window_) ++count_;
    if (++fresh_count_ == window_) {
      running_ = fresh_;
      fresh_count_ = 0;
      clear_sums(fresh_);
    }
  }

  // Sensor k has λ valid samples in the window.
  bool ready(int k) const { return dirty_[k] == 0; }
  int window() const { return window_; }

  // Centred co-moment Σ(x_i - x̄_i)(x_j - x̄_j) over the window on axis a.
  // Only meaningful when both sensors are ready.
  S comoment(int a, int i, int j) const {
    const int lo = i < j ? i : j, hi = i < j ? j : i;
    const S si = running_.sum[a][lo], sj = running_.sum[a][hi];
    return running_.prod[a][pair_index(lo, hi)] - si * sj / static_cast<S>(window_);
  }

 private:
  struct Acc {
    S anchor[3][N];
    S sum[3][N];
    S prod[3][kPairs];
  };

  static void clear(Acc& acc) { std::memset(&acc, 0, sizeof acc); }
  static void clear_sums(Acc& acc) {
    std::memset(acc.sum, 0, sizeof acc.sum);
    std::memset(acc.prod, 0, sizeof acc.prod);
  }
  static void set_anchor(Acc& acc, const S (&u)[N][3], std::uint8_t mask) {
    for (int k = 0; k < N; ++k)
      if (mask & (1u << k))
        for (int a = 0; a < 3; ++a) acc.anchor[a][k] = u[k][a];
  }
  template <int Sign, typename Get>
  static void accumulate(Acc& acc, std::uint8_t mask, Get get) {
    for (int a = 0; a < 3; ++a) {
      S d[N];
      for (int k = 0; k < N; ++k)
        d[k] = (mask & (1u << k)) ? get(k, a) - acc.anchor[a][k] : S(0);
      for (int i = 0; i < N; ++i) {
        acc.sum[a][i] += Sign * d[i];
        for (int j = i; j < N; ++j) acc.prod[a][pair_index(i, j)] += Sign * d[i] * d[j];
      }
    }
  }
  static void add(Acc& acc, const S (&u)[N][3], std::uint8_t mask) {
    accumulate<1>(acc, mask, [&](int k, int a) { return u[k][a]; });
  }
  static void remove(Acc& acc, const S* slot, std::uint8_t mask) {
    accumulate<-1>(acc, mask, [&](int k, int a) { return slot[k * 3 + a]; });
  }

  Acc running_;
  Acc fresh_;
  S* values_ = nullptr;
  std::uint8_t* valid_ = nullptr;
  int window_ = 0;
  int head_ = 0;
  int count_ = 0;
  int fresh_count_ = 0;
  int dirty_[N];
};

}  // namespace skewmag::fusion
