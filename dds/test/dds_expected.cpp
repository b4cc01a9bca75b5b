// dds_expected LOG PREFIX: what the publisher must put on the wire for a
// `--replay LOG --stamp recorded` run, computed without DDS: the log goes
// through io::Replayer (the fusion exactly as `skewmag replay` runs it) and
// the message mapping, and the rows are written in the subscriber's CSV
// format. The DDS tests compare the subscriber's recording with these files.
#include <cstdio>
#include <cstring>
#include <string>

#include "dds_common.hpp"
#include "io/dataset.hpp"
#include "io/geometry.hpp"
#include "io/replay.hpp"
#include "mapping.hpp"

namespace io = skewmag::io;
namespace sd = skewmag::dds;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: dds_expected LOG PREFIX\n");
    return 2;
  }
  io::DatasetReader reader;
  if (reader.open(argv[1]) != SKEWMAG_OK) {
    std::fprintf(stderr, "dds_expected: %s: %s\n", argv[1], reader.error().message);
    return 1;
  }
  const int n = reader.columns().sensors;
  io::ReplayOptions ro;  // correlation, λ = 50, declination 0, tilt on: the publisher's defaults
  ro.use_gyro = true;    // the publisher passes gx,gy,gz when the log has them, as `skewmag replay`
  if (const char* ef = reader.metadata_value("earth_field")) {  // as the publisher and `skewmag replay`
    double f = 0.0, inc = 0.0;
    if (std::sscanf(ef, "%lf uT, I %lf", &f, &inc) == 2 && f >= 1.0 && f <= 200.0 && inc >= -90.0 &&
        inc <= 90.0) {
      ro.reference_field_ut = f;
      ro.reference_inclination_deg = inc;
    }
  }
  std::string text = "skewmag-geometry 1\n";
  bool meta = true;
  for (int k = 0; k < n && meta; ++k) {
    const char* v = reader.metadata_value(("sensor" + std::to_string(k)).c_str());
    if (!v) meta = false;
    else text += "sensor " + std::to_string(k) + " " + v + "\n";
  }
  if (!meta || io::geometry_parse(text.c_str(), &ro.geometry, nullptr) != SKEWMAG_OK)
    io::geometry_from_spec(n == 3 ? "paper" : "tetrahedron", n, &ro.geometry, nullptr);
  io::Replayer rp;
  if (rp.init(ro, n) != SKEWMAG_OK) {
    std::fprintf(stderr, "dds_expected: cannot create the fusion\n");
    return 1;
  }
  sd::BuilderConfig bc;
  bc.sensor_count = static_cast<std::uint32_t>(n);
  for (int k = 0; k < n; ++k) std::memcpy(bc.mounting[k], ro.geometry.rotation[k], sizeof bc.mounting[k]);
  sd::MessageBuilder b(bc);

  const std::string prefix = argv[2];
  std::FILE* fm = std::fopen((prefix + ".mag.csv").c_str(), "w");
  std::FILE* fh = std::fopen((prefix + ".heading.csv").c_str(), "w");
  std::FILE* fd = std::fopen((prefix + ".diag.csv").c_str(), "w");
  if (!fm || !fh || !fd) {
    std::fprintf(stderr, "dds_expected: cannot write %s.*.csv\n", prefix.c_str());
    return 1;
  }
  sd::csv_header_mag(fm);
  sd::csv_header_imu(fh);
  sd::csv_header_diag(fd, static_cast<std::uint32_t>(n));
  io::Record r;
  skewmag_output out;
  std::uint64_t seq = 0;
  skewmag_status st;
  while ((st = reader.next(&r)) == SKEWMAG_OK) {
    if (rp.step(r, &out) != SKEWMAG_OK) {
      std::fprintf(stderr, "dds_expected: the fusion refused line %ld\n", reader.line());
      return 1;
    }
    skewmag_sample_set s;
    std::memset(&s, 0, sizeof s);
    s.struct_size = sizeof s;
    s.sensor_count = static_cast<std::uint32_t>(n);
    s.t = r.t;
    for (int k = 0; k < n; ++k) {
      std::memcpy(s.field_ut[k], r.field_ut[k], sizeof s.field_ut[k]);
      s.flags[k] = r.flags[k];
    }
    if (r.has_accel) {
      s.has_accel = 1;
      std::memcpy(s.accel, r.accel_m_s2, sizeof s.accel);
    }
    if (r.has_gyro) {
      s.has_gyro = 1;
      std::memcpy(s.gyro_rad_s, r.gyro_rad_s, sizeof s.gyro_rad_s);
    }
    b.build(s, out, 0, seq++, 0);
    sd::csv_row_mag(fm, b.magnetic_field());
    sd::csv_row_imu(fh, b.imu());
    sd::csv_row_diag(fd, b.diagnostics(), -1);
  }
  std::fclose(fm);
  std::fclose(fh);
  std::fclose(fd);
  if (st != SKEWMAG_ERR_NOT_READY) {
    std::fprintf(stderr, "dds_expected: %s: line %ld: %s\n", argv[1], reader.line(), reader.error().message);
    return 1;
  }
  std::printf("dds_expected: %llu rows\n", static_cast<unsigned long long>(seq));
  return 0;
}
