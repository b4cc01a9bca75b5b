// `skewmag plot`: Fig. 8 of the paper for a dataset or a simulated scenario.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "command.hpp"
#include "io/dataset.hpp"
#include "io/geometry.hpp"
#include "sim/plot.hpp"
#include "sim/scenario.hpp"

namespace {

namespace io = skewmag::io;
namespace sim = skewmag::sim;

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: skewmag plot FILE --out PLOT.svg [--geometry paper|tetrahedron|GEOMETRY_FILE]\n"
               "                    (default: the file's '# sensorK:' metadata, else paper/tetrahedron)\n"
               "                    [--from S] [--to S] [--no-tilt] [--title TEXT]\n"
               "       skewmag plot --scenario NAME [--seed N] [--duration S] --out PLOT.svg ...\n\n"
               "Replays the dataset (or simulates the scenario) with raw, kalman and\n"
               "correlation lambda=10/50 and draws each heading against heading_ref, the\n"
               "heading errors and the disturbance magnitude (the paper's Fig. 8) as SVG.\n"
               "--from/--to restrict the time span (seconds).\n");
}

int fail_parse(const char* what, const io::ParseError& e) {
  if (e.line) std::fprintf(stderr, "skewmag plot: %s: line %ld: %s\n", what, e.line, e.message);
  else std::fprintf(stderr, "skewmag plot: %s: %s\n", what, e.message);
  return 1;
}

int run_plot(int argc, char** argv) {
  std::string file, out, geometry, scenario, title;
  std::uint64_t seed = 1;
  double duration = 0.0, from = -INFINITY, to = INFINITY;
  bool no_tilt = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    char* end = nullptr;
    errno = 0;
    auto number = [&](double* dst) {
      *dst = std::strtod(v, &end);
      return !*end && std::isfinite(*dst);
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--no-tilt")) {
      no_tilt = true;
      continue;
    } else if (a[0] == '-' && a[1] == '-' && !v) {
      std::fprintf(stderr, "skewmag plot: %s needs a value\n", a);
      return 2;
    } else if (!std::strcmp(a, "--out")) {
      out = v;
    } else if (!std::strcmp(a, "--geometry")) {
      geometry = v;
    } else if (!std::strcmp(a, "--scenario")) {
      scenario = v;
    } else if (!std::strcmp(a, "--title")) {
      title = v;
    } else if (!std::strcmp(a, "--seed")) {
      const unsigned long long s = std::strtoull(v, &end, 10);
      if (errno || *end || *v == '-') {
        std::fprintf(stderr, "skewmag plot: bad --seed '%s'\n", v);
        return 2;
      }
      seed = s;
    } else if (!std::strcmp(a, "--duration")) {
      if (!number(&duration) || !(duration > 0)) {
        std::fprintf(stderr, "skewmag plot: bad --duration '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--from")) {
      if (!number(&from)) {
        std::fprintf(stderr, "skewmag plot: bad --from '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--to")) {
      if (!number(&to)) {
        std::fprintf(stderr, "skewmag plot: bad --to '%s'\n", v);
        return 2;
      }
    } else if (a[0] == '-' && a[1] != '\0') {
      std::fprintf(stderr, "skewmag plot: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    } else if (file.empty()) {
      file = a;
      continue;
    } else {
      std::fprintf(stderr, "skewmag plot: unexpected argument '%s'\n", a);
      return 2;
    }
    ++i;
  }
  if (out.empty() || file.empty() == scenario.empty()) {
    usage(stderr);
    return 2;
  }

  std::vector<io::Record> records;
  io::Geometry g;
  double ref_ut = 0.0, ref_inc = 0.0;  // the Earth's field, for the detector and the dipole tracker
  io::ParseError perr;
  int n = 3;
  std::string what = file;
  if (!scenario.empty()) {
    if (!sim::find_scenario(scenario)) {
      std::fprintf(stderr, "skewmag plot: unknown scenario '%s'\n", scenario.c_str());
      return 2;
    }
    if (io::geometry_from_spec(geometry.empty() ? "paper" : geometry.c_str(), 3, &g, &perr) != SKEWMAG_OK)
      return fail_parse(geometry.c_str(), perr);
    sim::SimulationSpec spec;
    if (sim::make_scenario(scenario, seed, g, &spec) != SKEWMAG_OK) return 1;
    if (duration > 0.0) spec.duration_s = duration;
    ref_ut = spec.scene.earth.total_ut;
    ref_inc = spec.scene.earth.inclination_deg;
    sim::simulate(spec, seed, [&](const io::Record& r) {
      if (r.t >= from && r.t <= to) records.push_back(r);
      return true;
    });
    what = scenario + " (seed " + std::to_string(seed) + ")";
  } else {
    io::DatasetReader reader;
    if (reader.open(file.c_str()) != SKEWMAG_OK) return fail_parse(file.c_str(), reader.error());
    n = reader.columns().sensors;
    // As replay: --geometry, else the file's '# sensorK:' metadata, else a preset.
    const char* spec = geometry.empty() ? (n == 3 ? "paper" : "tetrahedron") : geometry.c_str();
    if ((!geometry.empty() || !io::geometry_from_log_metadata(reader, &g)) &&
        io::geometry_from_spec(spec, n, &g, &perr) != SKEWMAG_OK)
      return fail_parse(spec, perr);
    if (g.sensors != n) {
      std::fprintf(stderr, "skewmag plot: the geometry has %d sensors, the file %d\n", g.sensors, n);
      return 1;
    }
    io::Record r;
    skewmag_status st;
    while ((st = reader.next(&r)) == SKEWMAG_OK)
      if (r.t >= from && r.t <= to) records.push_back(r);
    if (st != SKEWMAG_ERR_NOT_READY) return fail_parse(file.c_str(), reader.error());
    if (const char* s = reader.metadata_value("scenario")) what = file + " (" + s + ")";
    io::earth_field_from_log_metadata(reader, &ref_ut, &ref_inc);  // as replay
  }
  sim::HeadingPlot plot;
  plot.title = title.empty() ? "Heading vs reference: " + what : title;
  const skewmag_status st = sim::build_heading_plot(records, g, !no_tilt, &plot, ref_ut, ref_inc);
  if (st == SKEWMAG_ERR_NOT_DETERMINED) {
    std::fprintf(stderr, "skewmag plot: no row has heading_ref in the chosen span\n");
    return 1;
  }
  if (st != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag plot: %s\n", skewmag_strerror(st));
    return 1;
  }
  const std::string svg = sim::render_heading_svg(plot);
  std::FILE* f = out == "-" ? stdout : std::fopen(out.c_str(), "wb");
  if (!f || std::fwrite(svg.data(), 1, svg.size(), f) != svg.size() || (f != stdout && std::fclose(f) != 0)) {
    std::fprintf(stderr, "skewmag plot: cannot write '%s'\n", out.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("plot", "heading of every method against the reference (Fig. 8) as SVG", run_plot);
