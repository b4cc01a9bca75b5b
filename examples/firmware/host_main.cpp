// The firmware example's application on the host: the same code path as on
// the MCU (stub transport → AK8963 driver → float fusion in a static arena),
// checked here because the host can run it.
#include <cstdio>

#include "app.hpp"

int main() {
  const firmware::RunResult r = firmware::run(4);
  std::printf("status %s, %u updates, %u headings, max error %.3f deg, fusion %zu of %zu arena bytes\n",
              skewmag_status_name(r.status), r.updates, r.headings, static_cast<double>(r.max_error_deg),
              r.fusion_bytes, firmware::kFusionArenaBytes);
  // ±3 counts (0.45 µT) of noise on a 21 µT horizontal field: ~1° per sensor.
  return r.status == SKEWMAG_OK && r.headings > 0 && r.max_error_deg < 2.0f ? 0 : 1;
}
