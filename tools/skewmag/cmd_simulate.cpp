// `skewmag simulate SCENARIO --out FILE`: writes a simulated dataset.
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "command.hpp"
#include "io/geometry.hpp"
#include "sim/scenario.hpp"
#include "sim/scenario_calibration.hpp"

namespace {

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: skewmag simulate SCENARIO [--seed N] [--duration S]\n"
               "                        [--geometry paper|tetrahedron|GEOMETRY_FILE]\n"
               "                        [--calibration-out CAL] --out FILE\n"
               "       skewmag simulate --list\n\n"
               "Simulates three (or the geometry's n) AK8963C magnetometers, a gyroscope and an\n"
               "accelerometer on a platform and writes the dataset format (docs/dataset.md).\n"
               "--seed N (default 1) makes the run reproducible bit for bit; --duration in\n"
               "seconds (default: the scenario's); --out - writes to stdout.\n"
               "--calibration-out CAL writes the chips' exact static calibration as a\n"
               "calibration file (docs/calibration.md), what a perfect fit would find, for\n"
               "`skewmag replay --calibration CAL` (the detector needs calibrated sensors).\n\nscenarios:\n");
  for (const auto& s : skewmag::sim::scenarios())
    std::fprintf(to, "  %-17s %s (default %.0f s)\n", s.name, s.summary, s.default_duration_s);
}

bool parse_u64(const char* s, std::uint64_t* v) {
  if (!s || !*s || *s == '-') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long x = std::strtoull(s, &end, 10);
  if (errno || *end) return false;
  *v = x;
  return true;
}

bool parse_positive(const char* s, double* v) {
  if (!s) return false;
  char* end = nullptr;
  const double x = std::strtod(s, &end);
  if (*end || !(x > 0.0) || x > 1e7) return false;
  *v = x;
  return true;
}

int run_simulate(int argc, char** argv) {
  std::string scenario, out, calibration_out, geometry = "paper";
  std::uint64_t seed = 1;
  double duration = 0.0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&](const char* opt) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "skewmag simulate: %s needs a value\n", opt);
        return nullptr;
      }
      return argv[++i];
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--list")) {
      for (const auto& s : skewmag::sim::scenarios()) std::printf("%s\t%s\n", s.name, s.summary);
      return 0;
    } else if (!std::strcmp(a, "--seed")) {
      const char* v = value(a);
      if (!v) return 2;
      if (!parse_u64(v, &seed)) {
        std::fprintf(stderr, "skewmag simulate: --seed wants a non-negative integer, not '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--duration")) {
      const char* v = value(a);
      if (!v) return 2;
      if (!parse_positive(v, &duration)) {
        std::fprintf(stderr, "skewmag simulate: --duration wants seconds > 0, not '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--geometry")) {
      const char* v = value(a);
      if (!v) return 2;
      geometry = v;
    } else if (!std::strcmp(a, "--calibration-out")) {
      const char* v = value(a);
      if (!v) return 2;
      calibration_out = v;
    } else if (!std::strcmp(a, "--out")) {
      const char* v = value(a);
      if (!v) return 2;
      out = v;
    } else if (a[0] == '-' && a[1] != '\0') {
      std::fprintf(stderr, "skewmag simulate: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    } else if (scenario.empty()) {
      scenario = a;
    } else {
      std::fprintf(stderr, "skewmag simulate: unexpected argument '%s'\n", a);
      return 2;
    }
  }
  if (scenario.empty() || out.empty()) {
    usage(stderr);
    return 2;
  }
  if (!skewmag::sim::find_scenario(scenario)) {
    std::fprintf(stderr, "skewmag simulate: unknown scenario '%s' (try --list)\n", scenario.c_str());
    return 2;
  }
  skewmag::io::Geometry g;
  skewmag::io::ParseError perr;
  // The geometry file decides n; the presets use 3 sensors.
  skewmag_status st = skewmag::io::geometry_from_spec(geometry.c_str(), 3, &g, &perr);
  if (st != SKEWMAG_OK) {
    if (perr.line)
      std::fprintf(stderr, "skewmag simulate: %s: line %ld: %s\n", geometry.c_str(), perr.line, perr.message);
    else
      std::fprintf(stderr, "skewmag simulate: %s: %s\n", geometry.c_str(), perr.message);
    return 1;
  }
  skewmag::sim::SimulationSpec spec;
  st = skewmag::sim::make_scenario(scenario, seed, g, &spec);
  if (st != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag simulate: %s\n", skewmag_strerror(st));
    return 1;
  }
  if (duration > 0.0) spec.duration_s = duration;
  std::vector<skewmag::io::MetadataEntry> meta = {
      {"generator", std::string("skewmag simulate ") + skewmag_version_string()},
      {"scenario", scenario},
      {"seed", std::to_string(seed)},
      {"geometry", geometry},
  };
  // The calibration first: a path that cannot be written leaves no log either.
  if (!calibration_out.empty()) {
    std::string notes[skewmag::calibration::kFileMaxSensors];
    notes[0] = "exact static calibration of skewmag simulate " + scenario + " --seed " + std::to_string(seed) +
               " (the AK8963C model's gain and bias)";
    std::string error;
    if (!skewmag::calibration::save_calibration_file(
            calibration_out, skewmag::sim::exact_calibration_set(spec, seed), notes, &error)) {
      std::fprintf(stderr, "skewmag simulate: %s\n", error.c_str());
      return 1;
    }
  }
  const bool tty = isatty(STDERR_FILENO) && out != "-";
  st = skewmag::sim::simulate_to_file(spec, seed, meta, out.c_str(), [tty](double f) {
    if (tty) std::fprintf(stderr, "\rsimulating %3.0f%%", 100.0 * f);
  });
  if (tty) std::fprintf(stderr, "\r                \r");
  if (st != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag simulate: cannot write '%s': %s\n", out.c_str(), skewmag_strerror(st));
    return 1;
  }
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("simulate", "simulate a scenario to a dataset file (physics + AK8963C model)", run_simulate);
