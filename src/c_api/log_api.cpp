// C API for reading dataset logs: wraps io::DatasetReader.
#include <cstdio>
#include <cstring>
#include <new>

#include "c_api/c_api_util.hpp"
#include "io/dataset.hpp"
#include "skewmag/log.h"

struct skewmag_log_s {
  skewmag::io::DatasetReader reader;
};

namespace {

using namespace skewmag::capi;
namespace io = skewmag::io;

constexpr std::size_t kErrorSizeV1 = sizeof(skewmag_log_error);
constexpr std::size_t kExtrasSizeV1 = sizeof(skewmag_log_extras);

bool error_ok(const skewmag_log_error* e) {
  return !e || struct_size_ok(e, e->struct_size, kErrorSizeV1, sizeof(skewmag_log_error));
}

void set_error(skewmag_log_error* e, const io::ParseError& pe) {
  if (!e) return;
  skewmag_log_error full;
  std::memset(&full, 0, sizeof full);
  full.struct_size = sizeof full;
  full.line = pe.line > 0 ? static_cast<std::uint64_t>(pe.line) : 0;
  std::snprintf(full.message, sizeof full.message, "%s", pe.message);
  copy_out(full, e);
}

}  // namespace

extern "C" {

skewmag_status skewmag_log_open(const char* path, skewmag_log** log, skewmag_log_error* error) {
  SKEWMAG_TRY {
    if (!path || !log) return SKEWMAG_ERR_NULL;
    if (!error_ok(error)) return SKEWMAG_ERR_STRUCT_SIZE;
    skewmag_log* h = new (std::nothrow) skewmag_log_s;
    if (!h) return SKEWMAG_ERR_NO_MEMORY;
    const skewmag_status st = h->reader.open(path);
    if (st != SKEWMAG_OK) {
      set_error(error, h->reader.error());
      delete h;
      return st;
    }
    *log = h;
    return SKEWMAG_OK;
  }
  SKEWMAG_CATCH_ALL
}

void skewmag_log_close(skewmag_log* log) {
  try {
    delete log;
  } catch (...) {
  }
}

skewmag_status skewmag_log_info(const skewmag_log* log, uint32_t* sensor_count, uint32_t* columns) {
  SKEWMAG_TRY {
    if (!log) return SKEWMAG_ERR_NULL;
    const io::Columns& c = log->reader.columns();
    if (sensor_count) *sensor_count = static_cast<uint32_t>(c.sensors);
    if (columns)
      *columns = (c.heading_ref ? SKEWMAG_LOG_HEADING_REF : 0u) | (c.gyro ? SKEWMAG_LOG_GYRO : 0u) |
                 (c.accel ? SKEWMAG_LOG_ACCEL : 0u) | (c.disturbance_ref ? SKEWMAG_LOG_DISTURBANCE_REF : 0u) |
                 (c.hofl ? SKEWMAG_LOG_HOFL : 0u);
    return SKEWMAG_OK;
  }
  SKEWMAG_CATCH_ALL
}

skewmag_status skewmag_log_read(skewmag_log* log, skewmag_sample_set* sample, skewmag_log_extras* extras,
                                skewmag_log_error* error) {
  SKEWMAG_TRY {
    if (!log || !sample) return SKEWMAG_ERR_NULL;
    if (!struct_size_ok(sample, sample->struct_size, kSampleSizeV1, sizeof(skewmag_sample_set)) ||
        (extras && !struct_size_ok(extras, extras->struct_size, kExtrasSizeV1, sizeof(skewmag_log_extras))) ||
        !error_ok(error))
      return SKEWMAG_ERR_STRUCT_SIZE;
    io::Record r;
    const skewmag_status st = log->reader.next(&r);
    if (st != SKEWMAG_OK) {
      if (st == SKEWMAG_ERR_PARSE || st == SKEWMAG_ERR_IO) set_error(error, log->reader.error());
      return st;
    }
    const skewmag_sample_set s = io::sample_set_from_record(r, true, true);
    copy_out(s, sample);
    if (extras) {
      skewmag_log_extras e;
      std::memset(&e, 0, sizeof e);
      e.struct_size = sizeof e;
      e.has_heading_ref = r.has_heading_ref;
      e.heading_ref_deg = r.heading_ref_deg;
      e.has_gyro = r.has_gyro;
      std::memcpy(e.gyro_rad_s, r.gyro_rad_s, sizeof e.gyro_rad_s);
      e.has_disturbance_ref = r.has_disturbance_ref;
      e.disturbance_ref_ut = r.disturbance_ref_ut;
      copy_out(e, extras);
    }
    return SKEWMAG_OK;
  }
  SKEWMAG_CATCH_ALL
}

}  // extern "C"
