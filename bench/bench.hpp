// Shared by the benchmark's two files: the figures main() prints after the
// Google Benchmark table.
#pragma once

#include <string>

namespace bench {

// Float vs double heading over long runs; prints the largest difference.
// Returns false when a figure could not be produced.
bool report_float_accuracy(double* worst_deg);

// `skewmag replay` of a 1.2-million-row log: wall time, peak RSS, and the
// parser alone. fuse_ns: the C API's per-update cost from this run (for the
// parse/fuse comparison). Returns false when the CLI is not built.
bool report_replay(double fuse_ns);

}  // namespace bench
