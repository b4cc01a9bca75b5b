// skewmag-dds-sub: a small consumer of skewmag-dds-pub's topics. Prints or
// records (CSV) what it receives, and reports sequence gaps and end-to-end
// latency (acquisition → receipt) in one summary line at the end.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dds/dds.h"
#include "dds_common.hpp"
#include "io/cli_values.hpp"

namespace {

namespace sd = skewmag::dds;
namespace io = skewmag::io;

const char* const kProg = "skewmag-dds-sub";
constexpr int kBatch = 64;

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: %s [options]\n\n"
               "Subscribes to skewmag-dds-pub's topics (loopback-only configuration unless\n"
               "CYCLONEDDS_URI or --dds-config says otherwise) and, at the end (SIGINT/SIGTERM,\n"
               "--count, --duration or --idle-timeout), prints one summary line:\n"
               "  diagnostics, first/last sequence number, gaps, missing, out_of_order, mag,\n"
               "  heading, latency median/p99/max in us, receive rate\n"
               "Latency = CLOCK_MONOTONIC at receipt - acquired_monotonic_ns of the diagnostics\n"
               "sample (meaningful when publisher and subscriber share the host).\n\n"
               "  --csv PREFIX          record PREFIX.mag.csv, PREFIX.heading.csv, PREFIX.diag.csv\n"
               "  --print               print one line per diagnostics sample\n"
               "  --count N             stop once every topic has delivered N samples\n"
               "  --duration S          stop after S seconds\n"
               "  --idle-timeout S      stop S seconds after the last sample (once one arrived)\n"
               "  --domain N            DDS domain (default 0)\n"
               "  --dds-config FILE     Cyclone XML (default: CYCLONEDDS_URI, else cyclonedds-loopback.xml)\n"
               "  --mag-topic T / --heading-topic T / --diag-topic T   ('none' skips one)\n"
               "reader QoS (default reliable keep-all, so that a recording misses nothing):\n%s",
               kProg, sd::kQosUsage);
}

struct Reader {
  std::string topic_name;
  dds_entity_t reader = 0;
  dds_entity_t condition = 0;
  std::FILE* csv = nullptr;
  unsigned long long received = 0;
  bool enabled() const { return reader > 0; }
};

bool make_reader(dds_entity_t pp, dds_entity_t ws, const dds_topic_descriptor_t* desc, const dds_qos_t* qos,
                 Reader* r) {
  if (r->topic_name == "none") return true;
  const dds_entity_t topic = dds_create_topic(pp, desc, r->topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) {
    std::fprintf(stderr, "%s: topic %s: %s\n", kProg, r->topic_name.c_str(), dds_strretcode(topic));
    return false;
  }
  r->reader = dds_create_reader(pp, topic, qos, nullptr);
  if (r->reader < 0) {
    std::fprintf(stderr, "%s: reader %s: %s\n", kProg, r->topic_name.c_str(), dds_strretcode(r->reader));
    return false;
  }
  r->condition = dds_create_readcondition(r->reader, DDS_ANY_STATE);
  dds_waitset_attach(ws, r->condition, r->reader);
  return true;
}

std::FILE* open_csv(const std::string& prefix, const char* suffix) {
  const std::string path = prefix + suffix;
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "%s: cannot write %s: %s\n", kProg, path.c_str(), std::strerror(errno));
    return nullptr;
  }
  // Line buffered: a subscriber killed mid-run leaves whole rows behind.
  std::setvbuf(f, nullptr, _IOLBF, 1 << 16);
  return f;
}

double percentile_us(std::vector<std::int64_t>& v, double p) {
  if (v.empty()) return 0.0;
  const std::size_t i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - (p > 0 ? 1 : 0);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return static_cast<double>(v[i]) * 1e-3;
}

int run(int argc, char** argv) {
  sd::QosOptions qos;
  qos.history = sd::HistoryKind::KeepAll;
  std::string dds_config, csv_prefix;
  long domain = 0, count = 0;
  double duration = 0.0, idle_timeout = 0.0;
  bool print = false;
  Reader mag{"rt/imu/mag"}, heading{"rt/imu/data"}, diag{"rt/skewmag/diagnostics"};
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const int q = sd::parse_qos_option(argc, argv, &i, &qos, kProg);
    if (q < 0) return 2;
    if (q > 0) continue;
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    }
    if (!std::strcmp(a, "--print")) {
      print = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: unknown option or missing value: '%s'\n", kProg, a);
      return 2;
    }
    const char* v = argv[++i];
    bool ok = true;
    if (!std::strcmp(a, "--csv")) csv_prefix = v;
    else if (!std::strcmp(a, "--count")) ok = io::parse_long(v, 0, 0x7FFFFFFF, &count);
    else if (!std::strcmp(a, "--duration")) ok = io::parse_double(v, 0.0, 1e9, &duration);
    else if (!std::strcmp(a, "--idle-timeout")) ok = io::parse_double(v, 0.0, 1e9, &idle_timeout);
    else if (!std::strcmp(a, "--domain")) ok = io::parse_long(v, 0, 232, &domain);
    else if (!std::strcmp(a, "--dds-config")) dds_config = v;
    else if (!std::strcmp(a, "--mag-topic")) mag.topic_name = v;
    else if (!std::strcmp(a, "--heading-topic")) heading.topic_name = v;
    else if (!std::strcmp(a, "--diag-topic")) diag.topic_name = v;
    else {
      std::fprintf(stderr, "%s: unknown option '%s'\n", kProg, a);
      usage(stderr);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "%s: bad value '%s' for %s\n", kProg, v, a);
      return 2;
    }
  }

  std::string uri, err;
  if (!sd::ensure_dds_config(dds_config.empty() ? nullptr : dds_config.c_str(), &uri, &err)) {
    std::fprintf(stderr, "%s: %s\n", kProg, err.c_str());
    return 1;
  }
  const dds_entity_t pp = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (pp < 0) {
    std::fprintf(stderr, "%s: participant: %s (configuration %s)\n", kProg, dds_strretcode(pp), uri.c_str());
    return 1;
  }
  const dds_entity_t ws = dds_create_waitset(pp);
  dds_qos_t* rq = sd::make_qos(qos);
  const bool ok = make_reader(pp, ws, &sensor_msgs_msg_dds__MagneticField__desc, rq, &mag) &&
                  make_reader(pp, ws, &sensor_msgs_msg_dds__Imu__desc, rq, &heading) &&
                  make_reader(pp, ws, &skewmag_msgs_msg_dds__FusionDiagnostics__desc, rq, &diag);
  dds_delete_qos(rq);
  if (!ok) {
    dds_delete(pp);
    return 1;
  }
  if (!csv_prefix.empty()) {
    if (mag.enabled() && !(mag.csv = open_csv(csv_prefix, ".mag.csv"))) return 1;
    if (heading.enabled() && !(heading.csv = open_csv(csv_prefix, ".heading.csv"))) return 1;
    if (diag.enabled() && !(diag.csv = open_csv(csv_prefix, ".diag.csv"))) return 1;
    if (mag.csv) sd::csv_header_mag(mag.csv);
    if (heading.csv) sd::csv_header_imu(heading.csv);
  }

  sd::catch_stop_signals();
  std::fprintf(stderr, "%s: topics %s %s %s; QoS %s; domain %ld; %s\n", kProg, mag.topic_name.c_str(),
               heading.topic_name.c_str(), diag.topic_name.c_str(), sd::describe(qos).c_str(), domain, uri.c_str());

  std::vector<std::int64_t> latency;
  latency.reserve(1 << 16);
  unsigned long long gaps = 0, missing = 0, out_of_order = 0;
  bool have_seq = false;
  unsigned long long first_seq = 0, last_seq = 0;
  bool diag_header_done = false;
  const std::int64_t start_ns = sd::monotonic_ns();
  std::int64_t first_rx_ns = 0, last_rx_ns = 0;
  void* buf[kBatch];
  dds_sample_info_t info[kBatch];

  while (!sd::stop_requested()) {
    const std::int64_t now = sd::monotonic_ns();
    if (duration > 0 && static_cast<double>(now - start_ns) * 1e-9 >= duration) break;
    if (idle_timeout > 0 && last_rx_ns && static_cast<double>(now - last_rx_ns) * 1e-9 >= idle_timeout) break;
    if (count > 0) {
      bool all = true;
      for (const Reader* r : {&mag, &heading, &diag})
        if (r->enabled() && r->received < static_cast<unsigned long long>(count)) all = false;
      if (all) break;
    }
    dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(50));
    for (Reader* r : {&mag, &heading, &diag}) {
      if (!r->enabled()) continue;
      for (;;) {
        buf[0] = nullptr;  // loan
        const dds_return_t n = dds_take(r->reader, buf, info, kBatch, kBatch);
        if (n <= 0) break;
        const std::int64_t rx = sd::monotonic_ns();
        if (!first_rx_ns) first_rx_ns = rx;
        last_rx_ns = rx;
        for (dds_return_t k = 0; k < n; ++k) {
          if (!info[k].valid_data) continue;
          ++r->received;
          if (r == &mag) {
            if (r->csv) sd::csv_row_mag(r->csv, *static_cast<const sensor_msgs_msg_dds__MagneticField_*>(buf[k]));
          } else if (r == &heading) {
            if (r->csv) sd::csv_row_imu(r->csv, *static_cast<const sensor_msgs_msg_dds__Imu_*>(buf[k]));
          } else {
            const auto& d = *static_cast<const skewmag_msgs_msg_dds__FusionDiagnostics_*>(buf[k]);
            const std::int64_t lat = rx - d.acquired_monotonic_ns;
            latency.push_back(lat);
            const unsigned long long seq = d.sequence_number;
            if (!have_seq) {
              have_seq = true;
              first_seq = seq;
            } else if (seq == last_seq + 1) {
            } else if (seq > last_seq + 1) {
              ++gaps;
              missing += seq - last_seq - 1;
            } else {
              ++out_of_order;
            }
            if (!have_seq || seq > last_seq) last_seq = seq;
            if (r->csv) {
              if (!diag_header_done) sd::csv_header_diag(r->csv, d.sensors._length);
              diag_header_done = true;
              sd::csv_row_diag(r->csv, d, lat);
            }
            if (print)
              std::printf("seq %llu t %.3f heading %.2f status 0x%03X valid 0x%X latency %.1f us\n", seq, d.t,
                          d.heading_deg, d.status, d.valid_mask, static_cast<double>(lat) * 1e-3);
          }
        }
        dds_return_loan(r->reader, buf, n);
        if (n < kBatch) break;
      }
    }
  }
  for (Reader* r : {&mag, &heading, &diag})
    if (r->csv) std::fclose(r->csv);
  const double span = last_rx_ns > first_rx_ns ? static_cast<double>(last_rx_ns - first_rx_ns) * 1e-9 : 0.0;
  const double median = percentile_us(latency, 0.5);
  const double p99 = percentile_us(latency, 0.99);
  const double max = latency.empty() ? 0.0 : static_cast<double>(*std::max_element(latency.begin(), latency.end())) * 1e-3;
  std::printf(
      "%s: diagnostics=%llu first_seq=%llu last_seq=%llu gaps=%llu missing=%llu out_of_order=%llu mag=%llu "
      "heading=%llu latency_us_median=%.1f latency_us_p99=%.1f latency_us_max=%.1f rate_hz=%.0f%s\n",
      kProg, diag.received, first_seq, last_seq, gaps, missing, out_of_order, mag.received, heading.received, median,
      p99, max, span > 0 ? static_cast<double>(diag.received > 0 ? diag.received - 1 : 0) / span : 0.0,
      sd::stop_requested() ? " stopped_by_signal=1" : "");
  std::fflush(stdout);
  dds_delete(pp);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return run(argc, argv); }
