// `skewmag calibrate LOG --out CAL`: fits every sensor's hard/soft iron and
// alignment from a dataset log (the library does the arithmetic) and writes
// the calibration file.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "command.hpp"
#include "io/dataset.hpp"
#include "io/geometry.hpp"
#include "sim/scenario_calibration.hpp"
#include "skewmag/calibration.h"

namespace {

namespace io = skewmag::io;

void usage(std::FILE* to) {
  std::fprintf(
      to,
      "usage: skewmag calibrate LOG --out CAL [--field-ut F] [--geometry paper|tetrahedron|FILE]\n"
      "                         [--align others|reference|none] [--inclination-deg I]\n"
      "                         [--no-planar] [--min-samples N] [--max-residual-ut R]\n"
      "       skewmag calibrate --simulate LOG [--truth CAL] [--seed N] [--duration S]\n"
      "                         [--sensors N] [--geometry paper|tetrahedron|FILE]\n\n"
      "Estimates each sensor's hard iron, soft iron and misalignment from a dataset\n"
      "log (docs/dataset.md) recorded while the platform was turned through many\n"
      "orientations in a clean field, and writes a calibration file (docs/calibration.md).\n"
      "--field-ut: the local field magnitude to map onto (e.g. from `skewmag geomag`);\n"
      "  default: the file's '# earth_field:' metadata, else the ellipsoid's own size.\n"
      "--geometry: the nominal mountings (default: the file's '# sensorK:' metadata,\n"
      "  else paper for 3 sensors, tetrahedron otherwise).\n"
      "--align: others (default; each sensor to the mean of the others, the rotation\n"
      "  common to all is not observable), reference (to the field implied by the\n"
      "  heading_ref column, the accelerometer columns when present, the field\n"
      "  magnitude and --inclination-deg or the '# earth_field:' metadata), none.\n"
      "--no-planar: refuse planar data instead of falling back to a 2-D fit.\n"
      "Prints one line per sensor with the fit quality; exits 1 when the data do not\n"
      "determine the calibration, saying what is missing.\n\n"
      "--simulate writes the simulator's calibration scenario instead: uncalibrated\n"
      "sensors (hard iron within +-50 uT, soft iron +-10 %%, misalignment +-3 deg per\n"
      "axis, drawn from --seed, default 1) tumbled by hand for --duration seconds\n"
      "(default 60) in Munich's field; --truth writes their true calibration.\n");
}

bool parse_double(const char* v, double* out) {
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(v, &end);
  return !errno && end != v && !*end && std::isfinite(*out);
}

void print_error(const char* what, const io::ParseError& e) {
  if (e.line) std::fprintf(stderr, "skewmag calibrate: %s: line %ld: %s\n", what, e.line, e.message);
  else std::fprintf(stderr, "skewmag calibrate: %s: %s\n", what, e.message);
}

// The geometry `skewmag simulate` writes as '# sensorK: R(9) p(3)'.
bool geometry_from_metadata(const io::DatasetReader& r, io::Geometry* g) {
  std::string text = "skewmag-geometry 1\n";
  for (int k = 0; k < r.columns().sensors; ++k) {
    char key[24];
    std::snprintf(key, sizeof key, "sensor%d", k);
    const char* v = r.metadata_value(key);
    if (!v) return false;
    text += "sensor " + std::to_string(k) + " " + v + "\n";
  }
  return io::geometry_parse(text.c_str(), g, nullptr) == SKEWMAG_OK && g->sensors == r.columns().sensors;
}

// '# earth_field: 48.123 uT, I 64.000 deg, D 3.000 deg' (as the simulator writes it).
bool earth_field_from_metadata(const io::DatasetReader& r, double* f_ut, double* incl_deg) {
  const char* v = r.metadata_value("earth_field");
  return v && std::sscanf(v, "%lf uT, I %lf deg", f_ut, incl_deg) == 2 && std::isfinite(*f_ut) &&
         *f_ut > 0.0 && std::isfinite(*incl_deg);
}

const char* kind_name(skewmag_fit_kind k) {
  return k == SKEWMAG_FIT_ELLIPSOID ? "ellipsoid" : k == SKEWMAG_FIT_PLANAR ? "planar-2d" : "none";
}

int simulate(const std::string& log, const std::string& truth, const std::string& geometry, int sensors,
             unsigned long long seed, double duration) {
  skewmag::sim::CalibrationScenario sc = skewmag::sim::default_calibration_scenario(sensors);
  if (!geometry.empty()) {
    io::ParseError perr;
    if (io::geometry_from_spec(geometry.c_str(), sensors, &sc.geometry, &perr) != SKEWMAG_OK) {
      print_error(geometry.c_str(), perr);
      return 1;
    }
  }
  if (duration > 0.0) sc.duration_s = duration;
  const skewmag_status st = skewmag::sim::simulate_calibration(sc, seed, log.c_str(),
                                                               truth.empty() ? nullptr : truth.c_str(), nullptr);
  if (st != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag calibrate: --simulate: %s\n", skewmag_strerror(st));
    return 1;
  }
  std::printf("wrote %s (%d sensors, %.0f s, seed %llu)%s%s\n", log.c_str(), sc.geometry.sensors, sc.duration_s,
              seed, truth.empty() ? "" : " and the truth to ", truth.c_str());
  return 0;
}

int run_calibrate(int argc, char** argv) {
  std::string log, out, geometry, sim_log, truth;
  double seed = 1, duration = 0, sensors = 3;
  double field_ut = -1.0, inclination = NAN, max_residual = 0.0;
  long min_samples = 100;
  bool allow_planar = true;
  std::string align = "others";
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&](const char* opt) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "skewmag calibrate: %s needs a value\n", opt);
        return nullptr;
      }
      return argv[++i];
    };
    auto number = [&](const char* opt, double lo, double hi, double* outv) -> bool {
      const char* v = value(opt);
      if (!v) return false;
      if (!parse_double(v, outv) || *outv < lo || *outv > hi) {
        std::fprintf(stderr, "skewmag calibrate: %s wants a number in [%g, %g], not '%s'\n", opt, lo, hi, v);
        return false;
      }
      return true;
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--out")) {
      const char* v = value(a);
      if (!v) return 2;
      out = v;
    } else if (!std::strcmp(a, "--field-ut")) {
      if (!number(a, 0.0, SKEWMAG_FIELD_LIMIT_UT, &field_ut)) return 2;
    } else if (!std::strcmp(a, "--inclination-deg")) {
      if (!number(a, -90.0, 90.0, &inclination)) return 2;
    } else if (!std::strcmp(a, "--max-residual-ut")) {
      if (!number(a, 0.0, SKEWMAG_FIELD_LIMIT_UT, &max_residual)) return 2;
    } else if (!std::strcmp(a, "--min-samples")) {
      double v = 0;
      if (!number(a, 10, 1e9, &v)) return 2;
      min_samples = static_cast<long>(v);
    } else if (!std::strcmp(a, "--geometry")) {
      const char* v = value(a);
      if (!v) return 2;
      geometry = v;
    } else if (!std::strcmp(a, "--align")) {
      const char* v = value(a);
      if (!v) return 2;
      align = v;
      if (align != "others" && align != "reference" && align != "none") {
        std::fprintf(stderr, "skewmag calibrate: --align wants others, reference or none, not '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--simulate") || !std::strcmp(a, "--truth")) {
      const char* v = value(a);
      if (!v) return 2;
      (a[2] == 's' ? sim_log : truth) = v;
    } else if (!std::strcmp(a, "--seed")) {
      if (!number(a, 0, 1e15, &seed)) return 2;
    } else if (!std::strcmp(a, "--duration")) {
      if (!number(a, 1, 1e5, &duration)) return 2;
    } else if (!std::strcmp(a, "--sensors")) {
      if (!number(a, 2, SKEWMAG_MAX_SENSORS, &sensors)) return 2;
    } else if (!std::strcmp(a, "--no-planar")) {
      allow_planar = false;
    } else if (a[0] == '-' && a[1] != '\0') {
      std::fprintf(stderr, "skewmag calibrate: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    } else if (log.empty()) {
      log = a;
    } else {
      std::fprintf(stderr, "skewmag calibrate: unexpected argument '%s'\n", a);
      return 2;
    }
  }
  if (!sim_log.empty()) {
    if (!log.empty() || !out.empty()) {
      std::fprintf(stderr, "skewmag calibrate: --simulate takes no LOG or --out\n");
      return 2;
    }
    return simulate(sim_log, truth, geometry, static_cast<int>(sensors),
                    static_cast<unsigned long long>(seed), duration);
  }
  if (log.empty() || out.empty()) {
    usage(stderr);
    return 2;
  }

  io::DatasetReader reader;
  skewmag_status st = reader.open(log.c_str());
  if (st != SKEWMAG_OK) {
    print_error(log.c_str(), reader.error());
    return 1;
  }
  const int n = reader.columns().sensors;
  io::Geometry g;
  std::string geometry_used = geometry;
  io::ParseError perr;
  if (!geometry.empty()) {
    if (io::geometry_from_spec(geometry.c_str(), n, &g, &perr) != SKEWMAG_OK) {
      print_error(geometry.c_str(), perr);
      return 1;
    }
  } else if (geometry_from_metadata(reader, &g)) {
    geometry_used = "file metadata";
  } else {
    geometry_used = n == 3 ? "paper" : "tetrahedron";
    if (io::geometry_from_spec(geometry_used.c_str(), n, &g, &perr) != SKEWMAG_OK) {
      print_error(log.c_str(), perr);
      return 1;
    }
  }
  if (g.sensors != n) {
    std::fprintf(stderr, "skewmag calibrate: the geometry has %d sensors, the log %d\n", g.sensors, n);
    return 1;
  }
  double meta_f = 0.0, meta_i = NAN;
  const bool have_meta = earth_field_from_metadata(reader, &meta_f, &meta_i);
  if (field_ut < 0.0) field_ut = have_meta ? meta_f : 0.0;
  if (std::isnan(inclination) && have_meta) inclination = meta_i;

  skewmag_calibration_fit_config cfg;
  skewmag_calibration_fit_config_default(&cfg);
  cfg.sensor_count = static_cast<uint32_t>(n);
  cfg.field_ut = field_ut;
  cfg.min_samples = static_cast<uint32_t>(min_samples);
  cfg.allow_planar = allow_planar ? 1u : 0u;
  cfg.max_residual_rms_ut = max_residual;
  cfg.alignment = align == "none"        ? SKEWMAG_ALIGNMENT_NONE
                  : align == "reference" ? SKEWMAG_ALIGNMENT_REFERENCE
                                         : SKEWMAG_ALIGNMENT_MEAN_OF_OTHERS;
  for (int k = 0; k < n; ++k) std::memcpy(cfg.mounting[k], g.rotation[k], sizeof cfg.mounting[k]);
  const bool use_ref = cfg.alignment == SKEWMAG_ALIGNMENT_REFERENCE;
  if (use_ref) {
    if (!reader.columns().heading_ref) {
      std::fprintf(stderr, "skewmag calibrate: --align reference needs a heading_ref column\n");
      return 1;
    }
    if (std::isnan(inclination) || !(field_ut > 0.0)) {
      std::fprintf(stderr, "skewmag calibrate: --align reference needs the field magnitude and "
                           "inclination (--field-ut, --inclination-deg, or '# earth_field:' metadata)\n");
      return 1;
    }
  }
  if (n == 1 && cfg.alignment == SKEWMAG_ALIGNMENT_MEAN_OF_OTHERS) cfg.alignment = SKEWMAG_ALIGNMENT_NONE;
  skewmag_calibration_fit* fit = nullptr;
  if ((st = skewmag_calibration_fit_create(&cfg, &fit)) != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag calibrate: %s\n", skewmag_strerror(st));
    return 1;
  }

  io::Record rec;
  long rows = 0, without_ref = 0;
  while ((st = reader.next(&rec)) == SKEWMAG_OK) {
    skewmag_sample_set s{};
    s.struct_size = sizeof s;
    s.sensor_count = static_cast<uint32_t>(n);
    s.t = rec.t;
    std::memcpy(s.field_ut, rec.field_ut, sizeof s.field_ut);
    std::memcpy(s.flags, rec.flags, sizeof s.flags);
    double ref[3];
    bool have_ref = false;
    if (use_ref && rec.has_heading_ref)
      have_ref = skewmag_calibration_reference_field(rec.heading_ref_deg,
                                                     rec.has_accel ? rec.accel_m_s2 : nullptr,
                                                     field_ut, inclination, ref) == SKEWMAG_OK;
    if (use_ref && !have_ref) {
      ++without_ref;  // a row without a usable reference cannot feed the alignment
      continue;
    }
    if ((st = skewmag_calibration_fit_add_set(fit, &s, have_ref ? ref : nullptr)) != SKEWMAG_OK) {
      std::fprintf(stderr, "skewmag calibrate: %s: line %ld: %s\n", log.c_str(), reader.line(),
                   skewmag_strerror(st));
      skewmag_calibration_fit_destroy(fit);
      return 1;
    }
    ++rows;
  }
  if (st != SKEWMAG_ERR_NOT_READY) {
    print_error(log.c_str(), reader.error());
    skewmag_calibration_fit_destroy(fit);
    return 1;
  }
  const skewmag_status solved = skewmag_calibration_fit_solve(fit);
  std::printf("log %s: %ld rows, %d sensors, geometry %s, field %s, alignment %s%s\n", log.c_str(), rows,
              n, geometry_used.c_str(),
              field_ut > 0.0 ? (std::to_string(field_ut) + " uT").c_str() : "ellipsoid's own size",
              align.c_str(), without_ref ? " (rows without heading_ref skipped)" : "");
  for (int k = 0; k < n; ++k) {
    skewmag_calibration_fit_result r{};
    r.struct_size = sizeof r;
    if (skewmag_calibration_fit_get_result(fit, static_cast<uint32_t>(k), &r) != SKEWMAG_OK) continue;
    if (r.status != SKEWMAG_OK) {
      std::printf("sensor %d: not determined: %s\n", k, r.message);
      continue;
    }
    std::printf("sensor %d: %s, %llu samples, hard iron (%.2f, %.2f, %.2f) uT, residual %.3f uT, "
                "coverage %.2f, predicted error offset %.3f uT / soft iron %.3f %%, correction %.3f deg%s\n",
                k, kind_name(r.kind), static_cast<unsigned long long>(r.samples), r.calibration.hard_iron_ut[0],
                r.calibration.hard_iron_ut[1], r.calibration.hard_iron_ut[2], r.residual_rms_ut, r.coverage,
                r.hard_iron_std_ut, 100.0 * r.soft_iron_rel_std, r.correction_deg,
                r.aligned ? "" : " (not aligned)");
  }
  if (solved != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag calibrate: not written: %s\n", skewmag_calibration_fit_message(fit));
    skewmag_calibration_fit_destroy(fit);
    return 1;
  }
  char msg[320];
  if ((st = skewmag_calibration_fit_save(fit, out.c_str(), msg, sizeof msg)) != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag calibrate: %s\n", msg[0] ? msg : skewmag_strerror(st));
    skewmag_calibration_fit_destroy(fit);
    return 1;
  }
  std::printf("%s\nwrote %s\n", skewmag_calibration_fit_message(fit), out.c_str());
  skewmag_calibration_fit_destroy(fit);
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("calibrate", "fit hard/soft iron and alignment from a log, write a calibration file",
                run_calibrate);
