// The detector adds no heap use to an update: a fusion with every evidence
// on (positions, reference field, accelerometer, gyro) updates under the malloc
// counter with zero calls, in a clean and in a disturbed stretch.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "malloc_counter.hpp"
#include "skewmag/skewmag.h"

namespace {

TEST(DetectionAlloc, CounterSeesAnAllocation) {
  long seen;
  {
    malloc_counter::Scope heap;
    void* volatile p = std::malloc(16);
    std::free(p);
    seen = heap.calls();
  }
  EXPECT_GE(seen, 2);
}

TEST(DetectionAlloc, UpdatesWithEveryEvidenceNeverAllocate) {
  skewmag_fusion_config c;
  skewmag_fusion_config_default(&c);
  for (int k = 0; k < 3; ++k) {
    c.position_m[k][0] = 0.02 * std::cos(2.0944 * k);
    c.position_m[k][1] = 0.02 * std::sin(2.0944 * k);
  }
  c.reference_field_ut = 48.6;
  c.reference_inclination_deg = 64.4;
  // Sensors aligned with the platform, so the clean stretch is clean and
  // the gyro evidence finds sets to learn its reference on; the noise-free
  // field's flat z axis drives ρ to 0, so the correlation evidence is kept
  // at or below 1.
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 9; ++i) c.mounting[k][i] = i % 4 == 0 ? 1.0 : 0.0;
  c.correlation_tolerance = 1.0;
  std::vector<skewmag_sample_set> sets(2000);
  for (std::size_t i = 0; i < sets.size(); ++i) {
    skewmag_sample_set& s = sets[i];
    s = skewmag_sample_set{};
    s.struct_size = sizeof s;
    s.sensor_count = 3;
    s.t = 0.01 * static_cast<double>(i);
    const double yaw = 0.5 * s.t;
    const double disturb = i >= 1000 ? 8.0 : 0.0;
    for (int k = 0; k < 3; ++k) {
      s.field_ut[k][0] = 21.0 * std::cos(yaw) + disturb * k;
      s.field_ut[k][1] = -21.0 * std::sin(yaw);
      s.field_ut[k][2] = 43.8;
    }
    s.has_accel = 1;
    s.accel[2] = -9.81;
    s.has_gyro = 1;  // the gyro evidence and its attitude filter too
    s.gyro_rad_s[2] = 0.5;
  }
  std::vector<skewmag_output> outs(sets.size());
  for (auto& o : outs) {
    o = skewmag_output{};
    o.struct_size = sizeof o;
  }
  skewmag_fusion* f = nullptr;
  ASSERT_EQ(skewmag_fusion_create(&c, &f), SKEWMAG_OK);
  long calls = 0;
  {
    malloc_counter::Scope heap;
    for (std::size_t i = 0; i < sets.size(); ++i) skewmag_fusion_update(f, &sets[i], &outs[i]);
    skewmag_fusion_last_output(f, &outs[0]);
    calls = heap.calls();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(outs[1999].status & SKEWMAG_OUT_DISTURBED) << "the disturbed stretch was detected";
  EXPECT_EQ(outs[1999].evidence_mask & 0x7u, 0x7u);
  EXPECT_TRUE(outs[999].evidence_mask & SKEWMAG_EVIDENCE_MASK_GYRO) << "the gyro evidence ran";
  skewmag_fusion_destroy(f);
}

}  // namespace
