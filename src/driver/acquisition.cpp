#include "driver/acquisition.hpp"

#include <cmath>

namespace skewmag::driver {

namespace {
constexpr std::uint64_t kRestartSpacingUs = 1000000;
}

Acquisition::Acquisition(const AcquisitionConfig& config, Ak8963* const* sensors) : config_(config) {
  for (std::uint32_t k = 0; k < config_.sensor_count; ++k) sensors_[k] = sensors[k];
  period_us_ = static_cast<std::uint64_t>(std::llround(1e6 / config_.rate_hz));
  if (period_us_ == 0) period_us_ = 1;
}

skewmag_status Acquisition::start() {
  skewmag_status first = SKEWMAG_OK;
  Ak8963& clock = *sensors_[0];
  for (std::uint32_t k = 0; k < config_.sensor_count; ++k) {
    const skewmag_status st = sensors_[k]->start();
    if (st != SKEWMAG_OK && first == SKEWMAG_OK) first = st;
    failures_[k] = st == SKEWMAG_OK ? 0 : config_.restart_after;
    have_last_[k] = false;
    last_restart_us_[k] = clock.now_us();
  }
  t0_us_ = clock.now_us();
  next_tick_us_ = t0_us_;
  started_ = true;
  return first;
}

skewmag_status Acquisition::step(skewmag_sample_set* set) {
  if (!started_) return SKEWMAG_ERR_STATE;
  Ak8963& clock = *sensors_[0];
  std::uint64_t now = clock.now_us();
  if (now < next_tick_us_) {
    clock.sleep_us(static_cast<std::uint32_t>(next_tick_us_ - now));
    now = clock.now_us();
  }
  const std::uint64_t tick = next_tick_us_;
  // Ticks that are already past are skipped, not caught up in a burst.
  do next_tick_us_ += period_us_;
  while (next_tick_us_ <= now);

  set->sensor_count = config_.sensor_count;
  set->t = static_cast<double>(tick - t0_us_) * 1e-6;
  set->has_accel = 0;
  set->reserved0 = 0;
  for (double& a : set->accel) a = 0.0;

  // Single-mode chips convert in parallel: trigger all, then collect.
  for (std::uint32_t k = 0; k < config_.sensor_count; ++k)
    if (sensors_[k]->started()) sensors_[k]->trigger();

  const std::uint64_t wait = config_.max_wait_us ? config_.max_wait_us : period_us_;
  const std::uint64_t deadline = tick + wait;
  for (std::uint32_t k = 0; k < config_.sensor_count; ++k) {
    Ak8963& dev = *sensors_[k];
    std::uint32_t flags = SKEWMAG_SAMPLE_MISSING;
    double field[3] = {0, 0, 0};
    skewmag_status st = SKEWMAG_ERR_STATE;
    if (dev.started()) {
      now = dev.now_us();
      const std::uint64_t left = deadline > now ? deadline - now : 0;
      Ak8963Sample s;
      // At least a short bound even when late, so a ready sample is taken.
      st = dev.read(static_cast<std::uint32_t>(left > 1000 ? left : 1000), &s);
      if (st == SKEWMAG_OK) {
        flags = 0;
        for (int i = 0; i < 3; ++i) field[i] = last_[k][i] = s.field_ut[i];
        have_last_[k] = true;
      } else if (st == SKEWMAG_ERR_OVERFLOW) {
        flags = SKEWMAG_SAMPLE_OVERFLOW;
      } else if ((st == SKEWMAG_ERR_TIMEOUT || st == SKEWMAG_ERR_NOT_READY) && have_last_[k]) {
        flags = SKEWMAG_SAMPLE_STALE;  // the fusion drops it; the value is kept for display
        for (int i = 0; i < 3; ++i) field[i] = last_[k][i];
      }
    }
    // A good or overflowed sample means the chip is talking; anything else
    // counts towards a restart, spaced out so a dead chip costs little.
    failures_[k] = (st == SKEWMAG_OK || st == SKEWMAG_ERR_OVERFLOW) ? 0 : failures_[k] + 1;
    now = dev.now_us();
    if (failures_[k] >= config_.restart_after && now - last_restart_us_[k] >= kRestartSpacingUs) {
      last_restart_us_[k] = now;
      if (dev.start() == SKEWMAG_OK) failures_[k] = 0;
    }
    for (int i = 0; i < 3; ++i) set->field_ut[k][i] = field[i];
    set->flags[k] = flags;
  }
  for (std::uint32_t k = config_.sensor_count; k < SKEWMAG_MAX_SENSORS; ++k) {
    set->flags[k] = 0;
    for (int i = 0; i < 3; ++i) set->field_ut[k][i] = 0.0;
  }
  return SKEWMAG_OK;
}

}  // namespace skewmag::driver
