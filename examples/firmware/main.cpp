// Bare-metal entry: runs the example and leaves the result where a debugger
// (or a test harness reading RAM) finds it; there is no console.
#include "app.hpp"

extern "C" {
volatile firmware::RunResult skewmag_fw_result;
volatile int skewmag_fw_done;
}

int main() {
  const firmware::RunResult r = firmware::run(4);
  skewmag_fw_result.status = r.status;
  skewmag_fw_result.updates = r.updates;
  skewmag_fw_result.headings = r.headings;
  skewmag_fw_result.max_error_deg = r.max_error_deg;
  skewmag_fw_result.fusion_bytes = r.fusion_bytes;
  skewmag_fw_done = 1;
  for (;;) {
  }
}
