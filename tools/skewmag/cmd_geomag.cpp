// `skewmag geomag`: the World Magnetic Model at one place and date. Parses
// arguments, asks the library (skewmag/geomag.h) and prints.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "command.hpp"
#include "geomag_query.hpp"
#include "skewmag/geomag.h"

namespace {

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: skewmag geomag --lat DEG --lon DEG [--height KM] --date YYYY-MM-DD|DECIMAL_YEAR\n"
               "                      [--cof FILE] [--json]\n\n"
               "The World Magnetic Model's field at a point: north/east/down components, horizontal\n"
               "and total intensity (nT), declination and inclination (deg), and their rates per year.\n\n"
               "  --lat DEG       geodetic latitude, -90..90 (north positive)\n"
               "  --lon DEG       longitude, -360..360 (east positive)\n"
               "  --height KM     height above the WGS-84 ellipsoid, -10..1000 km (default 0)\n"
               "  --date D        a calendar date (UTC, 00:00) or a decimal year, e.g. 2026-03-15 or 2026.2\n"
               "  --cof FILE      the coefficient file (WMM.COF); default: $%s, then the installed\n"
               "                  data file, then a copy embedded at build time\n"
               "  --json          one JSON object instead of the table\n",
               SKEWMAG_GEOMAG_ENV);
}

bool parse_number(const char* s, double* out) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0') return false;
  *out = v;
  return true;
}

const char* source_name(skewmag_geomag_source s) {
  switch (s) {
    case SKEWMAG_GEOMAG_SOURCE_TEXT: return "text";
    case SKEWMAG_GEOMAG_SOURCE_FILE: return "file";
    case SKEWMAG_GEOMAG_SOURCE_ENVIRONMENT: return "environment";
    case SKEWMAG_GEOMAG_SOURCE_DATA_DIR: return "data-dir";
    case SKEWMAG_GEOMAG_SOURCE_EMBEDDED: return "embedded";
    default: return "unknown";
  }
}

void json_string(const char* s) {
  std::putchar('"');
  for (; *s; ++s) {
    const unsigned char c = static_cast<unsigned char>(*s);
    if (c == '"' || c == '\\')
      std::printf("\\%c", c);
    else if (c < 0x20)
      std::printf("\\u%04x", c);
    else
      std::putchar(c);
  }
  std::putchar('"');
}

int run_geomag(int argc, char** argv) {
  const char* lat_s = nullptr;
  const char* lon_s = nullptr;
  const char* height_s = "0";
  const char* date_s = nullptr;
  const char* cof = nullptr;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!std::strcmp(a, "--json")) {
      json = true;
    } else if (has_value && !std::strcmp(a, "--lat")) {
      lat_s = argv[++i];
    } else if (has_value && !std::strcmp(a, "--lon")) {
      lon_s = argv[++i];
    } else if (has_value && !std::strcmp(a, "--height")) {
      height_s = argv[++i];
    } else if (has_value && !std::strcmp(a, "--date")) {
      date_s = argv[++i];
    } else if (has_value && !std::strcmp(a, "--cof")) {
      cof = argv[++i];
    } else {
      std::fprintf(stderr, "skewmag geomag: unknown or incomplete option '%s'\n\n", a);
      usage(stderr);
      return 2;
    }
  }
  if (!lat_s || !lon_s || !date_s) {
    std::fprintf(stderr, "skewmag geomag: --lat, --lon and --date are required\n\n");
    usage(stderr);
    return 2;
  }
  double lat = 0, lon = 0, height = 0, year = 0;
  char date_label[32];
  if (!parse_number(lat_s, &lat) || !parse_number(lon_s, &lon) || !parse_number(height_s, &height)) {
    std::fprintf(stderr, "skewmag geomag: --lat, --lon and --height take numbers\n");
    return 2;
  }
  if (!skewmag::cli::parse_geomag_date(date_s, &year, date_label, sizeof date_label)) {
    std::fprintf(stderr, "skewmag geomag: '%s' is neither a date YYYY-MM-DD nor a decimal year\n", date_s);
    return 2;
  }

  skewmag::cli::GeomagQuery q;
  q.latitude_deg = lat;
  q.longitude_deg = lon;
  q.height_km = height;
  q.decimal_year = year;
  q.cof = cof;
  skewmag_geomag_field f;
  skewmag_geomag_model_info info;
  if (!skewmag::cli::evaluate_geomag("geomag", q, &f, &info)) return 1;

  const bool gv = (f.flags & SKEWMAG_GEOMAG_GRID_VARIATION) != 0;
  if (json) {
    std::printf("{\"model\":");
    json_string(info.name);
    std::printf(",\"epoch\":%.1f,\"release_date\":", info.epoch);
    json_string(info.release_date);
    std::printf(",\"valid_from\":%.1f,\"valid_until\":%.1f,\"source\":\"%s\",\"origin\":", info.valid_from,
                info.valid_until, source_name(info.source));
    json_string(info.origin);
    std::printf(",\"latitude_deg\":%.6f,\"longitude_deg\":%.6f,\"height_km\":%.6f,\"decimal_year\":%.6f", lat,
                lon, height, year);
    std::printf(",\"north_nt\":%.6f,\"east_nt\":%.6f,\"down_nt\":%.6f,\"horizontal_nt\":%.6f,\"total_nt\":%.6f",
                f.north_nt, f.east_nt, f.down_nt, f.horizontal_nt, f.total_nt);
    std::printf(",\"declination_deg\":%.6f,\"inclination_deg\":%.6f,\"grid_variation_deg\":", f.declination_deg,
                f.inclination_deg);
    if (gv)
      std::printf("%.6f", f.grid_variation_deg);
    else
      std::printf("null");
    std::printf(",\"north_nt_per_year\":%.6f,\"east_nt_per_year\":%.6f,\"down_nt_per_year\":%.6f",
                f.north_nt_per_year, f.east_nt_per_year, f.down_nt_per_year);
    std::printf(",\"horizontal_nt_per_year\":%.6f,\"total_nt_per_year\":%.6f", f.horizontal_nt_per_year,
                f.total_nt_per_year);
    std::printf(",\"declination_deg_per_year\":%.6f,\"inclination_deg_per_year\":%.6f",
                f.declination_deg_per_year, f.inclination_deg_per_year);
    std::printf(",\"blackout_zone\":%s,\"caution_zone\":%s}\n",
                f.flags & SKEWMAG_GEOMAG_BLACKOUT_ZONE ? "true" : "false",
                f.flags & SKEWMAG_GEOMAG_CAUTION_ZONE ? "true" : "false");
    return 0;
  }

  std::printf("model     %s, epoch %.1f, released %s, valid %.1f to %.1f\n", info.name[0] ? info.name : "?",
              info.epoch, info.release_date[0] ? info.release_date : "?", info.valid_from, info.valid_until);
  std::printf("from      %s (%s)\n", info.origin, source_name(info.source));
  std::printf("point     latitude %.6f, longitude %.6f, height %.3f km above WGS-84\n", lat, lon, height);
  std::printf("date      %.6f%s\n\n", year, date_label);
  std::printf("                           value       per year\n");
  std::printf("X  north            %12.1f nT  %8.1f nT\n", f.north_nt, f.north_nt_per_year);
  std::printf("Y  east             %12.1f nT  %8.1f nT\n", f.east_nt, f.east_nt_per_year);
  std::printf("Z  down             %12.1f nT  %8.1f nT\n", f.down_nt, f.down_nt_per_year);
  std::printf("H  horizontal       %12.1f nT  %8.1f nT\n", f.horizontal_nt, f.horizontal_nt_per_year);
  std::printf("F  total            %12.1f nT  %8.1f nT\n", f.total_nt, f.total_nt_per_year);
  std::printf("I  inclination      %12.2f deg %8.2f deg\n", f.inclination_deg, f.inclination_deg_per_year);
  std::printf("D  declination      %12.2f deg %8.2f deg\n", f.declination_deg, f.declination_deg_per_year);
  if (gv) std::printf("GV grid variation   %12.2f deg\n", f.grid_variation_deg);
  if (f.flags & SKEWMAG_GEOMAG_BLACKOUT_ZONE)
    std::printf("\nblackout zone: H < 2000 nT, a compass is unreliable here\n");
  else if (f.flags & SKEWMAG_GEOMAG_CAUTION_ZONE)
    std::printf("\ncaution zone: 2000 nT <= H < 6000 nT, use a compass with care here\n");
  return 0;
}

}  // namespace

SKEWMAG_COMMAND("geomag", "World Magnetic Model field, declination and inclination at a place and date",
                run_geomag);
