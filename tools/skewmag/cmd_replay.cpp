// `skewmag replay FILE --method M`: runs a dataset through the library's
// fusion and writes the heading per sample, or a JSON summary.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "command.hpp"
#include "geomag_query.hpp"
#include "io/cli_values.hpp"
#include "io/dataset.hpp"
#include "io/geometry.hpp"
#include "io/replay.hpp"

namespace {

namespace io = skewmag::io;

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: skewmag replay FILE --method METHOD [--window N]\n"
               "                      [--geometry paper|tetrahedron|GEOMETRY_FILE] [--declination DEG]\n"
               "                      [--calibration CAL] [--no-tilt] [--gyro|--no-gyro]\n"
               "                      [--out FILE] [--summary] [--reference-field UT --inclination DEG]\n"
               "                      [--lat DEG --lon DEG --date D [--height KM] [--cof FILE]]\n"
               "       skewmag replay --list-methods\n\n"
               "Fuses every row of a dataset (docs/dataset.md; FILE - is stdin) and writes\n"
               "t,heading_deg,magnetic_heading_deg,status[,heading_ref,error_deg],\n"
               "heading_sigma_deg,heading_source, the source's position and moment to --out\n"
               "(stdout by default). --summary prints one JSON object instead (or as well,\n"
               "with --out): samples, rmse_deg, max_abs_err_deg, mean_err_deg against\n"
               "heading_ref (errors wrapped to +-180; the magnetic heading is compared).\n"
               "--window: lambda for correlation (default 50). --geometry: the mountings\n"
               "(default: the file's '# sensorK:' metadata, else paper for 3 sensors,\n"
               "tetrahedron otherwise). --declination: added to heading_deg (default 0).\n"
               "--calibration: a calibration file (skewmag calibrate) applied before fusion.\n"
               "--no-tilt: ignore ax,ay,az (treat the platform as level).\n"
               "--gyro (default): pass gx,gy,gz when the file has them (gyroscope aiding,\n"
               "docs/gyro.md); --no-gyro: ignore them.\n"
               "--reference-field/--inclination: the Earth's field here (e.g. from skewmag\n"
               "geomag) for the detector's norm and dip evidence (docs/detection.md); default:\n"
               "the file's '# earth_field:' metadata, else unknown (those evidences off).\n"
               "--lat/--lon/--date [--height] [--cof]: where and when the log was taken (as\n"
               "skewmag geomag takes them): the World Magnetic Model gives the declination\n"
               "and the reference field and inclination (not with --declination or\n"
               "--reference-field).\n"
               "Rows end with disturbance_score,disturbed,ev_norm,ev_dip,ev_gradient,ev_correlation,ev_gyro.\n");
}

void json_string(std::FILE* f, const char* s) {
  std::fputc('"', f);
  for (; *s; ++s) {
    const unsigned char c = static_cast<unsigned char>(*s);
    if (c == '"' || c == '\\') std::fprintf(f, "\\%c", c);
    else if (c < 0x20) std::fprintf(f, "\\u%04x", c);
    else std::fputc(c, f);
  }
  std::fputc('"', f);
}

void print_error(const char* what, const io::ParseError& e) {
  if (e.line) std::fprintf(stderr, "skewmag replay: %s: line %ld: %s\n", what, e.line, e.message);
  else std::fprintf(stderr, "skewmag replay: %s: %s\n", what, e.message);
}

int run_replay(int argc, char** argv) {
  std::string file, out, geometry, method_name, calibration;
  unsigned window = SKEWMAG_WINDOW_PAPER_LONG;
  double declination = 0.0;
  double reference_field = -1.0, inclination = 0.0;  // -1: not given
  bool inclination_given = false;
  bool summary = false, no_tilt = false, gyro = true, declination_given = false;
  skewmag::cli::GeomagQuery place;
  bool lat_given = false, lon_given = false, date_given = false, place_option = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&](const char* opt) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "skewmag replay: %s needs a value\n", opt);
        return nullptr;
      }
      return argv[++i];
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--list-methods")) {
      std::size_t n = 0;
      const io::MethodInfo* m = io::methods(&n);
      for (std::size_t k = 0; k < n; ++k) std::printf("%s\n", m[k].name);
      return 0;
    } else if (!std::strcmp(a, "--method")) {
      const char* v = value(a);
      if (!v) return 2;
      method_name = v;
    } else if (!std::strcmp(a, "--window")) {
      const char* v = value(a);
      if (!v) return 2;
      long w = 0;
      if (!io::parse_long(v, SKEWMAG_WINDOW_MIN, SKEWMAG_WINDOW_MAX, &w)) {
        std::fprintf(stderr, "skewmag replay: --window wants an integer %u..%u, not '%s'\n",
                     SKEWMAG_WINDOW_MIN, SKEWMAG_WINDOW_MAX, v);
        return 2;
      }
      window = static_cast<unsigned>(w);
    } else if (!std::strcmp(a, "--geometry")) {
      const char* v = value(a);
      if (!v) return 2;
      geometry = v;
    } else if (!std::strcmp(a, "--declination")) {
      const char* v = value(a);
      if (!v) return 2;
      if (!io::parse_double(v, -180.0, 180.0, &declination)) {
        std::fprintf(stderr, "skewmag replay: --declination wants degrees in [-180, 180], not '%s'\n", v);
        return 2;
      }
      declination_given = true;
    } else if (!std::strcmp(a, "--lat") || !std::strcmp(a, "--lon") || !std::strcmp(a, "--height")) {
      const char* v = value(a);
      if (!v) return 2;
      // The ranges skewmag_geomag_evaluate accepts.
      const bool lat = !std::strcmp(a, "--lat"), lon = !std::strcmp(a, "--lon");
      double lo = SKEWMAG_GEOMAG_MIN_HEIGHT_KM, hi = SKEWMAG_GEOMAG_MAX_HEIGHT_KM;
      double* to = &place.height_km;
      if (lat) lo = -90.0, hi = 90.0, to = &place.latitude_deg;
      if (lon) lo = -360.0, hi = 360.0, to = &place.longitude_deg;
      if (!io::parse_double(v, lo, hi, to)) {
        std::fprintf(stderr, "skewmag replay: %s wants %s in [%g, %g], not '%s'\n", a,
                     lat || lon ? "degrees" : "km", lo, hi, v);
        return 2;
      }
      (lat ? lat_given : lon ? lon_given : place_option) = true;
    } else if (!std::strcmp(a, "--date")) {
      const char* v = value(a);
      if (!v) return 2;
      char label[32];
      if (!skewmag::cli::parse_geomag_date(v, &place.decimal_year, label, sizeof label)) {
        std::fprintf(stderr, "skewmag replay: --date wants YYYY-MM-DD or a decimal year, not '%s'\n", v);
        return 2;
      }
      date_given = true;
    } else if (!std::strcmp(a, "--cof")) {
      const char* v = value(a);
      if (!v) return 2;
      place.cof = v;
      place_option = true;
    } else if (!std::strcmp(a, "--reference-field")) {
      const char* v = value(a);
      if (!v) return 2;
      if (!io::parse_double(v, 1.0, 200.0, &reference_field)) {
        std::fprintf(stderr, "skewmag replay: --reference-field wants uT in [1, 200], not '%s'\n", v);
        return 2;
      }
    } else if (!std::strcmp(a, "--inclination")) {
      const char* v = value(a);
      if (!v) return 2;
      if (!io::parse_double(v, -90.0, 90.0, &inclination)) {
        std::fprintf(stderr, "skewmag replay: --inclination wants degrees in [-90, 90], not '%s'\n", v);
        return 2;
      }
      inclination_given = true;
    } else if (!std::strcmp(a, "--out")) {
      const char* v = value(a);
      if (!v) return 2;
      out = v;
    } else if (!std::strcmp(a, "--calibration")) {
      const char* v = value("--calibration");
      if (!v) return 2;
      calibration = v;
    } else if (!std::strcmp(a, "--summary")) {
      summary = true;
    } else if (!std::strcmp(a, "--no-tilt")) {
      no_tilt = true;
    } else if (!std::strcmp(a, "--gyro")) {
      gyro = true;
    } else if (!std::strcmp(a, "--no-gyro")) {
      gyro = false;
    } else if (a[0] == '-' && a[1] != '\0') {
      std::fprintf(stderr, "skewmag replay: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    } else if (file.empty()) {
      file = a;
    } else {
      std::fprintf(stderr, "skewmag replay: unexpected argument '%s'\n", a);
      return 2;
    }
  }
  if (file.empty() || method_name.empty()) {
    usage(stderr);
    return 2;
  }
  const io::MethodInfo* method = io::find_method(method_name.c_str());
  if (!method) {
    std::fprintf(stderr, "skewmag replay: unknown method '%s' (see --list-methods)\n", method_name.c_str());
    return 2;
  }

  io::DatasetReader reader;
  skewmag_status st = reader.open(file.c_str());
  if (st != SKEWMAG_OK) {
    print_error(file.c_str(), reader.error());
    return 1;
  }
  const int n = reader.columns().sensors;
  io::ReplayOptions ro;
  ro.method = method->method;
  ro.window = window;
  ro.declination_deg = declination;
  ro.use_accel = !no_tilt;
  ro.use_gyro = gyro;
  std::string geometry_used = geometry;
  if (!geometry.empty()) {
    io::ParseError perr;
    if (io::geometry_from_spec(geometry.c_str(), n, &ro.geometry, &perr) != SKEWMAG_OK) {
      print_error(geometry.c_str(), perr);
      return 1;
    }
    if (ro.geometry.sensors != n) {
      std::fprintf(stderr, "skewmag replay: the geometry has %d sensors, the file %d\n", ro.geometry.sensors, n);
      return 1;
    }
  } else if (io::geometry_from_log_metadata(reader, &ro.geometry)) {
    geometry_used = "file metadata";
  } else {
    geometry_used = n == 3 ? "paper" : "tetrahedron";
    io::ParseError perr;
    if (io::geometry_from_spec(geometry_used.c_str(), n, &ro.geometry, &perr) != SKEWMAG_OK) {
      print_error(file.c_str(), perr);
      return 1;
    }
  }
  if ((reference_field > 0.0) != inclination_given) {
    std::fprintf(stderr, "skewmag replay: --reference-field and --inclination go together\n");
    return 2;
  }
  const bool at_place = lat_given || lon_given || date_given || place_option;
  if (at_place && !(lat_given && lon_given && date_given)) {
    std::fprintf(stderr, "skewmag replay: --lat, --lon and --date go together (--height and --cof with them)\n");
    return 2;
  }
  if (at_place && (declination_given || reference_field > 0.0)) {
    std::fprintf(stderr,
                 "skewmag replay: --lat/--lon/--date give the declination and the reference field; "
                 "not with --declination or --reference-field\n");
    return 2;
  }
  if (at_place) {
    skewmag_geomag_field f;
    skewmag_geomag_model_info info;
    if (!skewmag::cli::evaluate_geomag("replay", place, &f, &info)) return 1;
    // The library's mapping from a model point to the fusion's settings.
    skewmag_fusion_config c;
    skewmag_fusion_config_default(&c);
    if ((st = skewmag_geomag_apply_field(&f, &c)) != SKEWMAG_OK) {
      std::fprintf(stderr, "skewmag replay: the model's field cannot configure the fusion: %s\n",
                   skewmag_strerror(st));
      return 1;
    }
    ro.declination_deg = c.declination_deg;
    ro.reference_field_ut = c.reference_field_ut;
    ro.reference_inclination_deg = c.reference_inclination_deg;
  } else if (reference_field > 0.0) {
    ro.reference_field_ut = reference_field;
    ro.reference_inclination_deg = inclination;
  } else {
    io::earth_field_from_log_metadata(reader, &ro.reference_field_ut, &ro.reference_inclination_deg);
  }
  if (!calibration.empty()) ro.calibration_file = calibration.c_str();
  io::Replayer rp;
  if ((st = rp.init(ro, n)) != SKEWMAG_OK) {
    std::fprintf(stderr, "skewmag replay: cannot create the fusion: %s%s%s\n", skewmag_strerror(st),
                 rp.message()[0] ? ": " : "", rp.message());
    return 1;
  }

  std::FILE* rows = nullptr;
  bool own_rows = false;
  if (!out.empty() && out != "-") {
    rows = std::fopen(out.c_str(), "wb");
    if (!rows) {
      std::fprintf(stderr, "skewmag replay: cannot write '%s': %s\n", out.c_str(), std::strerror(errno));
      return 1;
    }
    own_rows = true;
  } else if (!summary || out == "-") {
    rows = stdout;
  }
  const io::ReplayRowFormat format(reader.columns());
  io::RowWriter writer(rows);
  if (rows) format.header(writer);
  const bool tty = isatty(STDERR_FILENO) != 0;
  io::Record rec;
  skewmag_output o;
  long count = 0;
  while ((st = reader.next(&rec)) == SKEWMAG_OK) {
    if ((st = rp.step(rec, &o)) != SKEWMAG_OK) {
      std::fprintf(stderr, "skewmag replay: %s: line %ld: the fusion refused the row: %s\n", file.c_str(),
                   reader.line(), skewmag_strerror(st));
      writer.flush();
      if (own_rows) std::fclose(rows);
      return 1;
    }
    ++count;
    if (rows) format.row(writer, rec, o);
    if (tty && count % 20000 == 0) std::fprintf(stderr, "\rreplayed %ld rows", count);
  }
  if (tty && count >= 20000) std::fprintf(stderr, "\r                          \r");
  const bool written = writer.flush() && (!rows || std::fflush(rows) == 0);
  if ((own_rows && std::fclose(rows) != 0) || !written) {
    std::fprintf(stderr, "skewmag replay: cannot write '%s'\n", own_rows ? out.c_str() : "stdout");
    return 1;
  }
  if (st != SKEWMAG_ERR_NOT_READY) {
    print_error(file.c_str(), reader.error());
    return 1;
  }
  if (summary) {
    const io::HeadingErrorStats& s = rp.stats();
    std::printf("{\"file\":");
    json_string(stdout, file.c_str());
    std::printf(",\"method\":\"%s\",\"window\":%u,\"gyro\":%s,\"geometry\":", method->name, window,
                gyro && reader.columns().gyro ? "true" : "false");
    json_string(stdout, geometry_used.c_str());
    std::printf(",\"rows\":%ld,\"samples\":%zu", count, s.samples);
    if (s.samples)
      std::printf(",\"rmse_deg\":%.4f,\"max_abs_err_deg\":%.4f,\"mean_err_deg\":%.4f", s.rmse_deg(), s.max_abs,
                  s.mean_deg());
    else
      std::printf(",\"rmse_deg\":null,\"max_abs_err_deg\":null,\"mean_err_deg\":null");
    std::printf("}\n");
  }
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("replay", "fuse a dataset with one method; per-sample headings or a JSON summary", run_replay);
