// The firmware example's application, free of anything board-specific so the
// host can run it too: three AK8963 drivers over a stub transport that serves
// a built-in log (samples.inc), their samples fused by a float fusion that
// lives in a static arena (skewmag_fusion_init; no heap).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skewmag/skewmag.h"

namespace firmware {

struct RunResult {
  skewmag_status status = SKEWMAG_OK;  // first error, if any
  std::uint32_t updates = 0;           // sample sets fused
  std::uint32_t headings = 0;          // of which with HEADING_VALID after the window filled
  float max_error_deg = 0.0f;          // |fused heading - logged heading|
  std::size_t fusion_bytes = 0;        // skewmag_fusion_size for the configuration
};

// Bytes reserved for the fusion: λ = 50, n = 3, float needs less than this on
// both Cortex-M4F and x86-64 (checked at run time against skewmag_fusion_size).
// The image leaves the 1.1 stages out (SKEWMAG_NO_STAGES); the host run of
// the same app links the whole library, whose handle also holds them.
#ifdef SKEWMAG_NO_STAGES
constexpr std::size_t kFusionArenaBytes = 5120;
#else
constexpr std::size_t kFusionArenaBytes = 8192;
#endif

// Runs `passes` times over the built-in log.
RunResult run(std::uint32_t passes);

}  // namespace firmware
