// The streaming fit is allocation-free: init into caller memory, adding
// samples, solving, reading results and applying them to a fusion make no
// heap call; every heap call of this process is counted
// (test/malloc_counter.hpp).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <vector>

#include "calibration_sim_fixture.hpp"
#include "malloc_counter.hpp"
#include "skewmag/calibration.h"

TEST(CalibrationAlloc, StreamingFitNeverTouchesTheHeap) {
  // Everything that may allocate happens before counting starts.
  for (const skewmag_alignment_mode mode : {SKEWMAG_ALIGNMENT_MEAN_OF_OTHERS, SKEWMAG_ALIGNMENT_REFERENCE}) {
    skewmag_calibration_fit_config c;
    skewmag_calibration_fit_config_default(&c);
    c.alignment = mode;
    c.field_ut = calibsim::kFieldUt;
    size_t size = 0, align = 0;
    ASSERT_EQ(skewmag_calibration_fit_size(&c, &size, &align), SKEWMAG_OK);
    std::vector<unsigned char> block(size + align);
    void* mem = block.data();
    while (reinterpret_cast<uintptr_t>(mem) % align) mem = static_cast<unsigned char*>(mem) + 1;
    calibsim::Log log(3, SKEWMAG_MOUNTING_PAPER, 9);
    std::vector<skewmag_sample_set> sets;
    std::vector<calibsim::Vec3> refs;
    for (int i = 0; i < 1500; ++i) {
      calibsim::Vec3 bp;
      sets.push_back(log.next(i < 1000 ? calibsim::Motion::Tumble : calibsim::Motion::Level, &bp));
      refs.push_back(bp);
    }
    skewmag_fusion_config fc;
    skewmag_fusion_config_default(&fc);
    skewmag_fusion* fusion = nullptr;
    ASSERT_EQ(skewmag_fusion_create(&fc, &fusion), SKEWMAG_OK);
    skewmag_calibration_fit_result r{};
    r.struct_size = sizeof r;

    malloc_counter::Scope heap;
    skewmag_calibration_fit* fit = nullptr;
    const skewmag_status init = skewmag_calibration_fit_init(&c, mem, size, &fit);
    skewmag_status added = SKEWMAG_OK;
    for (std::size_t i = 0; i < sets.size() && added == SKEWMAG_OK; ++i) {
      const double ref[3] = {refs[i].x(), refs[i].y(), refs[i].z()};
      added = skewmag_calibration_fit_add_set(fit, &sets[i], ref);
      if (added == SKEWMAG_OK && i % 7 == 0) added = skewmag_calibration_fit_add(fit, 1, sets[i].field_ut[1]);
    }
    const skewmag_status solved = skewmag_calibration_fit_solve(fit);
    const skewmag_status got = skewmag_calibration_fit_get_result(fit, 2, &r);
    const skewmag_status applied = skewmag_calibration_fit_apply(fit, fusion);
    const char* message = skewmag_calibration_fit_message(fit);
    heap.stop();

    EXPECT_EQ(heap.calls(), 0) << "heap calls during the streaming fit";
    EXPECT_EQ(init, SKEWMAG_OK);
    EXPECT_EQ(added, SKEWMAG_OK);
    EXPECT_EQ(solved, SKEWMAG_OK) << message;
    EXPECT_EQ(got, SKEWMAG_OK);
    EXPECT_EQ(applied, SKEWMAG_OK);
    skewmag_fusion_destroy(fusion);
  }
  // The counter does count (the test can fail).
  malloc_counter::Scope heap;
  void* volatile p = std::malloc(16);
  std::free(p);
  heap.stop();
  EXPECT_EQ(heap.calls(), 2);
}
