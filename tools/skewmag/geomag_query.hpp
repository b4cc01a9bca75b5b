// The World Magnetic Model at one place and date, as `skewmag geomag` prints
// it and `skewmag replay --lat/--lon/--date` configures the fusion with it.
// Argument handling and messages only; the model is the library's.
#pragma once

#include <cstddef>

#include "skewmag/geomag.h"

namespace skewmag::cli {

struct GeomagQuery {
  double latitude_deg = 0.0, longitude_deg = 0.0, height_km = 0.0, decimal_year = 0.0;
  const char* cof = nullptr;  // NULL: the library's default search
};

// "YYYY-MM-DD" (UTC midnight) or a decimal year. `label` gets " (YYYY-MM-DD)"
// for a calendar date, "" otherwise.
bool parse_geomag_date(const char* s, double* year, char* label, std::size_t label_size);

// Loads the model and evaluates it at q. On failure prints
// "skewmag <command>: <reason>" to stderr and returns false.
bool evaluate_geomag(const char* command, const GeomagQuery& q, skewmag_geomag_field* field,
                     skewmag_geomag_model_info* info);

}  // namespace skewmag::cli
