// `skewmag bench-detection`: true- and false-positive rates of the
// disturbance detector, each evidence alone, combined, and the baselines,
// on simulated scenarios with ground truth (docs/detection.md).
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "command.hpp"
#include "sim/bench_detection.hpp"

namespace {

namespace sim = skewmag::sim;

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: skewmag bench-detection [--seed N] [--runs N] [--duration S]\n"
               "         [--scenario NAME]... [--geometry paper|tetrahedron|GEOMETRY_FILE]\n"
               "         [--disturbed-ut X] [--clean-ut X] [--uncalibrated | --fitted-calibration]\n"
               "         [--level]\n"
               "         [--threshold X] [--norm-tol UT] [--dip-tol DEG] [--gradient-tol UT]\n"
               "         [--correlation-tol X] [--smoothing N] [--gyro-tol DEG]\n"
               "         [--check-tp RATE] [--check-fp RATE] [--check-detector NAME] [--check-each]\n\n"
               "Simulates each scenario (default: turntable-clean, turntable-magnet,\n"
               "magnet-pass, ferromagnetic, corridor; seed 1, 1 run), runs the library's\n"
               "detector and prints, per scenario and pooled, the true-positive rate\n"
               "(samples whose true disturbance at the platform centre exceeds\n"
               "--disturbed-ut, default 2 uT, that are flagged) and the false-positive rate\n"
               "(samples below --clean-ut, default 1 uT, flagged) for each evidence alone,\n"
               "the combined flag without and with the simulated gyro in the sample sets\n"
               "(the gyro column is its evidence alone), and the baselines. Sensors are\n"
               "calibrated with the simulator's true static errors unless --uncalibrated;\n"
               "--fitted-calibration: with what the library fits to a 60 s hand tumble of\n"
               "the same chips instead (skewmag_calibration_fit, reference alignment).\n"
               "--level: the platform is known level (no accelerometer in the sample sets).\n"
               "--check-tp/--check-fp: exit 3 unless the pooled flag of --check-detector\n"
               "(a column name, default combined) meets them; --check-each: every\n"
               "scenario's, each where it has samples of that class.\n");
}

bool parse_double(const char* v, double lo, double hi, double* out) {
  if (!v) return false;
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v, &end);
  if (errno || end == v || *end || !(d >= lo && d <= hi)) return false;
  *out = d;
  return true;
}

bool parse_long(const char* v, long lo, long hi, long* out) {
  if (!v || *v == '-') return false;
  char* end = nullptr;
  errno = 0;
  const long d = std::strtol(v, &end, 10);
  if (errno || end == v || *end || d < lo || d > hi) return false;
  *out = d;
  return true;
}

int run_bench_detection(int argc, char** argv) {
  sim::DetectionBenchOptions o;
  bool scenarios_given = false;
  double check_tp = -1.0, check_fp = -1.0;
  int check_detector = sim::kDetectCombined;
  bool check_each = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    bool ok = true;
    long n = 0;
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--uncalibrated")) {
      o.calibrate = false;
      continue;
    } else if (!std::strcmp(a, "--fitted-calibration")) {
      o.fitted = true;
      continue;
    } else if (!std::strcmp(a, "--level")) {
      o.level = true;
      continue;
    } else if (!std::strcmp(a, "--seed")) {
      char* end = nullptr;
      errno = 0;
      ok = v && *v != '-' && (o.seed = std::strtoull(v, &end, 10), !errno && end != v && !*end);
    } else if (!std::strcmp(a, "--runs")) {
      ok = parse_long(v, 1, 1000, &n);
      o.runs = static_cast<int>(n);
    } else if (!std::strcmp(a, "--duration")) {
      ok = parse_double(v, 1e-3, 1e5, &o.duration_s);
    } else if (!std::strcmp(a, "--scenario")) {
      ok = v != nullptr;
      if (ok) {
        if (!scenarios_given) o.scenarios.clear();
        scenarios_given = true;
        o.scenarios.push_back(v);
      }
    } else if (!std::strcmp(a, "--geometry")) {
      ok = v != nullptr;
      if (ok) o.geometry = v;
    } else if (!std::strcmp(a, "--disturbed-ut")) {
      ok = parse_double(v, 0.0, 1e4, &o.disturbed_ut);
    } else if (!std::strcmp(a, "--clean-ut")) {
      ok = parse_double(v, 0.0, 1e4, &o.clean_ut);
    } else if (!std::strcmp(a, "--threshold")) {
      ok = parse_double(v, 1e-9, 1e9, &o.config.detect_threshold);
    } else if (!std::strcmp(a, "--norm-tol")) {
      ok = parse_double(v, 1e-9, 1e9, &o.config.norm_tolerance_ut);
    } else if (!std::strcmp(a, "--dip-tol")) {
      ok = parse_double(v, 1e-9, 1e9, &o.config.dip_tolerance_deg);
    } else if (!std::strcmp(a, "--gradient-tol")) {
      ok = parse_double(v, 1e-9, 1e9, &o.config.gradient_tolerance_ut);
    } else if (!std::strcmp(a, "--correlation-tol")) {
      ok = parse_double(v, 1e-9, 1.0, &o.config.correlation_tolerance);
    } else if (!std::strcmp(a, "--gyro-tol")) {
      ok = parse_double(v, 1e-9, 180.0, &o.config.gyro_heading_tolerance_deg);
    } else if (!std::strcmp(a, "--check-detector")) {
      ok = v != nullptr && (check_detector = sim::bench_detector_from_name(v)) >= 0;
    } else if (!std::strcmp(a, "--check-each")) {
      check_each = true;
      continue;
    } else if (!std::strcmp(a, "--smoothing")) {
      ok = parse_long(v, 1, 1000, &n);
      o.config.detect_smoothing = static_cast<uint32_t>(n);
    } else if (!std::strcmp(a, "--check-tp")) {
      ok = parse_double(v, 0.0, 1.0, &check_tp);
    } else if (!std::strcmp(a, "--check-fp")) {
      ok = parse_double(v, 0.0, 1.0, &check_fp);
    } else {
      std::fprintf(stderr, "skewmag bench-detection: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "skewmag bench-detection: bad or missing value for %s\n", a);
      return 2;
    }
    ++i;
  }
  if (!o.calibrate && o.fitted) {
    std::fprintf(stderr, "skewmag bench-detection: --uncalibrated and --fitted-calibration exclude each other\n");
    return 2;
  }

  const bool tty = isatty(STDERR_FILENO) != 0;
  sim::DetectionBenchResult r;
  skewmag::io::ParseError err;
  const skewmag_status st = sim::run_detection_bench(o, &r, &err, [tty](double f) {
    if (tty) std::fprintf(stderr, "\rbenchmark %3.0f%%", 100.0 * f);
  });
  if (tty) std::fprintf(stderr, "\r                \r");
  if (st != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag bench-detection: %s%s%s\n", skewmag_strerror(st), err.message[0] ? ": " : "",
                 err.message);
    return 1;
  }

  std::printf("Disturbance detection: TP = flagged among samples with truth > %.2f uT, "
              "FP = flagged among samples with truth < %.2f uT (%%)\n",
              o.disturbed_ut, o.clean_ut);
  std::printf("geometry %s, seeds %llu..%llu, %s sensors%s, threshold %g, tolerances norm %g uT, dip %g deg, "
              "gradient %g uT, correlation %g, gyro %g deg, smoothing %u\n\n",
              o.geometry.c_str(), static_cast<unsigned long long>(o.seed),
              static_cast<unsigned long long>(o.seed + static_cast<std::uint64_t>(o.runs) - 1),
              !o.calibrate ? "uncalibrated" : o.fitted ? "fitted-calibration" : "exactly calibrated", o.level ? ", known level (no accelerometer)" : "",
              o.config.detect_threshold,
              o.config.norm_tolerance_ut, o.config.dip_tolerance_deg, o.config.gradient_tolerance_ut,
              o.config.correlation_tolerance, o.config.gyro_heading_tolerance_deg, o.config.detect_smoothing);
  std::printf("%-17s %8s %8s", "scenario", "n>thr", "n<clean");
  for (int d = 0; d < sim::kDetectorCount; ++d) std::printf(" | %-15s", sim::bench_detector_name(d));
  std::printf("\n%-35s", "");
  for (int d = 0; d < sim::kDetectorCount; ++d) std::printf(" | %7s %7s", "TP", "FP");
  std::printf("\n");
  auto cell = [](std::size_t num, std::size_t den) {
    if (den == 0) std::printf(" %7s", "-");
    else std::printf(" %7.2f", 100.0 * static_cast<double>(num) / static_cast<double>(den));
  };
  auto line = [&](const std::string& name, const sim::DetectionCounts& c) {
    std::printf("%-17s %8zu %8zu", name.c_str(), c.disturbed, c.clean);
    for (int d = 0; d < sim::kDetectorCount; ++d) {
      std::printf(" |");
      cell(c.tp[d], c.disturbed);
      cell(c.fp[d], c.clean);
    }
    std::printf("\n");
  };
  for (const auto& s : r.scenarios) line(s.name, s.counts);
  line("pooled", r.total);

  if (check_tp >= 0.0 || check_fp >= 0.0) {
    const int d = check_detector;
    bool all_ok = true;
    auto check = [&](const std::string& name, const sim::DetectionCounts& c, bool need_both) {
      const bool tp_ok = check_tp < 0.0 || (c.disturbed == 0 ? !need_both : c.tp_rate(d) >= check_tp);
      const bool fp_ok = check_fp < 0.0 || (c.clean == 0 ? !need_both : c.fp_rate(d) <= check_fp);
      char tp[16] = "-", fp[16] = "-";  // "-": no sample of that class
      if (c.disturbed) std::snprintf(tp, sizeof tp, "%.4f", c.tp_rate(d));
      if (c.clean) std::snprintf(fp, sizeof fp, "%.4f", c.fp_rate(d));
      std::printf("check %s %s: TP %s (want >= %.4f) %s, FP %s (want <= %.4f) %s\n", name.c_str(),
                  sim::bench_detector_name(d), tp, check_tp < 0 ? 0.0 : check_tp, tp_ok ? "ok" : "FAIL", fp,
                  check_fp < 0 ? 1.0 : check_fp, fp_ok ? "ok" : "FAIL");
      all_ok = all_ok && tp_ok && fp_ok;
    };
    std::printf("\n");
    if (check_each)
      for (const auto& s : r.scenarios) check(s.name, s.counts, false);
    check("pooled", r.total, true);
    if (!all_ok) return 3;
  }
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("bench-detection",
                "disturbance detection: TP/FP rates per evidence, combined and baselines, on scenarios",
                run_bench_detection);
