// skewmag-dds-pub: runs the chain (simulated chips, real chips or a log),
// fuses through the library and publishes the field, the heading and the
// diagnostics on Cyclone DDS, readable by ROS 2 nodes (docs/dds.md).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "dds/dds.h"
#include "dds_common.hpp"
#include "io/cli_values.hpp"
#include "io/replay.hpp"
#include "mapping.hpp"
#include "sources.hpp"

namespace {

namespace sd = skewmag::dds;
namespace io = skewmag::io;

const char* const kProg = "skewmag-dds-pub";

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: %s [SOURCE] [options]\n\n"
               "Fuses three skewed AK8963s and publishes on DDS (loopback-only configuration\n"
               "unless CYCLONEDDS_URI or --dds-config says otherwise):\n"
               "  <mag-topic>      sensor_msgs::msg::dds_::MagneticField_   fused field, tesla\n"
               "  <heading-topic>  sensor_msgs::msg::dds_::Imu_             heading as orientation\n"
               "  <diag-topic>     skewmag_msgs::msg::dds_::FusionDiagnostics_\n\n"
               "source (default --sim):\n"
               "  --sim                 three simulated chips on a turntable, 100 Hz real time\n"
               "  --bus DEV             AK8963s on a Linux i2c-dev node [--mpu9250 ADDR] [--addr A,B,C]\n"
               "  --replay FILE         a dataset (docs/dataset.md) at its recorded rate\n"
               "  --fast                no pacing: the simulated clock / the log as fast as possible\n"
               "  --speed X             --replay at X times its recorded rate (default 1)\n"
               "  --rate HZ             acquisition rate for --sim/--bus (default 100)\n"
               "  --rate-deg-s R        turntable rate for --sim (default 20)\n"
               "  --noise UT            chip noise for --sim, uT rms (default 0.3)\n"
               "  --duration S          stop after S seconds of data time (default 0: run on)\n"
               "  --count N             stop after N samples (default 0: run on)\n"
               "fusion:\n"
               "  --method correlation|kalman|raw   (default correlation)\n"
               "  --window N            lambda (default 50)\n"
               "  --declination DEG     added to the heading (default 0; --sim: the simulated field's)\n"
               "  --calibration FILE    a skewmag-calibration file (docs/calibration.md)\n"
               "DDS:\n"
               "  --domain N            DDS domain (default 0, as ROS_DOMAIN_ID)\n"
               "  --dds-config FILE     Cyclone XML (default: CYCLONEDDS_URI, else cyclonedds-loopback.xml)\n"
               "  --frame-id ID         header.frame_id (default imu_link, REP 145)\n"
               "  --mag-topic T         (default rt/imu/mag; 'none' disables)\n"
               "  --heading-topic T     (default rt/imu/data; 'none' disables)\n"
               "  --diag-topic T        (default rt/skewmag/diagnostics; 'none' disables)\n"
               "  --stamp now|recorded  replay stamps: now + (t - t0) (default) or t itself\n"
               "  --wait-subscribers N  before the first sample, wait until every topic has N readers\n"
               "  --wait-timeout S      bound on that wait (default 10)\n"
               "  --wait-settle-ms MS   then wait this long for the readers' side of the match (default 500)\n"
               "  --linger S            at the end, wait up to S s for reliable readers' acks (default 2)\n"
               "  --print-every N       print one line per N samples (default 0: only the summary)\n"
               "writer QoS (defaults match ROS 2's sensor-data and default profiles):\n%s",
               kProg, sd::kQosUsage);
}

struct Writer {
  std::string topic_name;
  dds_entity_t topic = 0;
  dds_entity_t writer = 0;
  unsigned long long sent = 0;
  unsigned long long errors = 0;
  bool enabled() const { return writer > 0; }
};

bool make_writer(dds_entity_t pp, const dds_topic_descriptor_t* desc, const dds_qos_t* qos, Writer* w) {
  if (w->topic_name == "none") return true;
  w->topic = dds_create_topic(pp, desc, w->topic_name.c_str(), nullptr, nullptr);
  if (w->topic < 0) {
    std::fprintf(stderr, "%s: topic %s: %s\n", kProg, w->topic_name.c_str(), dds_strretcode(w->topic));
    return false;
  }
  w->writer = dds_create_writer(pp, w->topic, qos, nullptr);
  if (w->writer < 0) {
    std::fprintf(stderr, "%s: writer %s: %s\n", kProg, w->topic_name.c_str(), dds_strretcode(w->writer));
    return false;
  }
  return true;
}

void write(Writer* w, const void* sample) {
  if (!w->enabled()) return;
  const dds_return_t rc = dds_write(w->writer, sample);
  if (rc == DDS_RETCODE_OK) ++w->sent;
  else ++w->errors;
}

uint32_t matched(const Writer& w) {
  dds_publication_matched_status_t s;
  if (dds_get_publication_matched_status(w.writer, &s) != DDS_RETCODE_OK) return 0;
  return s.current_count;
}

int run(int argc, char** argv) {
  sd::SourceOptions so;
  sd::QosOptions qos;
  std::string dds_config;
  long domain = 0, wait_subscribers = 0, print_every = 0, count = 0, wait_settle_ms = 500;
  double duration = 0.0, wait_timeout = 10.0, linger = 2.0;
  Writer mag{"rt/imu/mag"}, heading{"rt/imu/data"}, diag{"rt/skewmag/diagnostics"};
  int sources = 0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const int q = sd::parse_qos_option(argc, argv, &i, &qos, kProg);
    if (q < 0) return 2;
    if (q > 0) continue;
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    }
    if (!std::strcmp(a, "--sim") || !std::strcmp(a, "--fast")) {
      if (!std::strcmp(a, "--sim")) ++sources, so.kind = sd::SourceKind::Sim;
      else so.fast = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: unknown option or missing value: '%s'\n", kProg, a);
      usage(stderr);
      return 2;
    }
    const char* v = argv[++i];
    bool ok = true;
    long l = 0;
    if (!std::strcmp(a, "--bus")) ++sources, so.kind = sd::SourceKind::Bus, so.bus_path = v;
    else if (!std::strcmp(a, "--replay")) ++sources, so.kind = sd::SourceKind::Replay, so.replay_path = v;
    else if (!std::strcmp(a, "--mpu9250")) ok = io::parse_long(v, 0x68, 0x69, &so.mpu9250_addr, 0);
    else if (!std::strcmp(a, "--addr")) ok = io::parse_i2c_addrs(v, so.addrs);
    else if (!std::strcmp(a, "--rate")) ok = io::parse_double(v, 0.1, 200.0, &so.rate_hz);
    else if (!std::strcmp(a, "--speed")) ok = io::parse_double(v, 1e-3, 1e4, &so.speed);
    else if (!std::strcmp(a, "--rate-deg-s")) ok = io::parse_double(v, -3600.0, 3600.0, &so.table_rate_deg_s);
    else if (!std::strcmp(a, "--noise")) ok = io::parse_double(v, 0.0, 100.0, &so.noise_ut);
    else if (!std::strcmp(a, "--duration")) ok = io::parse_double(v, 0.0, 1e9, &duration);
    else if (!std::strcmp(a, "--count")) ok = io::parse_long(v, 0, 0x7FFFFFFF, &count);
    else if (!std::strcmp(a, "--window")) {
      ok = io::parse_long(v, SKEWMAG_WINDOW_MIN, SKEWMAG_WINDOW_MAX, &l);
      so.window = static_cast<unsigned>(l);
    } else if (!std::strcmp(a, "--method")) {
      const io::MethodInfo* m = io::find_method(v);
      if (m) so.method = m->method;
      ok = m != nullptr;
    } else if (!std::strcmp(a, "--declination")) {
      ok = io::parse_double(v, -180.0, 180.0, &so.declination_deg);
      so.declination_given = true;
    } else if (!std::strcmp(a, "--calibration")) so.calibration_path = v;
    else if (!std::strcmp(a, "--domain")) ok = io::parse_long(v, 0, 232, &domain);
    else if (!std::strcmp(a, "--dds-config")) dds_config = v;
    else if (!std::strcmp(a, "--frame-id")) so.frame_id = v;
    else if (!std::strcmp(a, "--mag-topic")) mag.topic_name = v;
    else if (!std::strcmp(a, "--heading-topic")) heading.topic_name = v;
    else if (!std::strcmp(a, "--diag-topic")) diag.topic_name = v;
    else if (!std::strcmp(a, "--stamp")) {
      if (!std::strcmp(v, "now")) so.stamp_recorded = false;
      else if (!std::strcmp(v, "recorded")) so.stamp_recorded = true;
      else ok = false;
    } else if (!std::strcmp(a, "--wait-subscribers")) ok = io::parse_long(v, 0, 1000, &wait_subscribers);
    else if (!std::strcmp(a, "--wait-timeout")) ok = io::parse_double(v, 0.0, 3600.0, &wait_timeout);
    else if (!std::strcmp(a, "--wait-settle-ms")) ok = io::parse_long(v, 0, 60000, &wait_settle_ms);
    else if (!std::strcmp(a, "--linger")) ok = io::parse_double(v, 0.0, 3600.0, &linger);
    else if (!std::strcmp(a, "--print-every")) ok = io::parse_long(v, 0, 0x7FFFFFFF, &print_every);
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
  if (sources > 1) {
    std::fprintf(stderr, "%s: give one source: --sim, --bus DEV or --replay FILE\n", kProg);
    return 2;
  }
  for (const Writer* w : {&mag, &heading, &diag})
    if (w->topic_name.empty()) {
      std::fprintf(stderr, "%s: empty topic name (use 'none' to disable a topic)\n", kProg);
      return 2;
    }

  // The configuration must be in place before the first participant exists.
  std::string uri, err;
  if (!sd::ensure_dds_config(dds_config.empty() ? nullptr : dds_config.c_str(), &uri, &err)) {
    std::fprintf(stderr, "%s: %s\n", kProg, err.c_str());
    return 1;
  }
  std::unique_ptr<sd::Source> source = sd::open_source(so, &err);
  if (!source) {
    std::fprintf(stderr, "%s: %s\n", kProg, err.c_str());
    return 1;
  }

  const dds_entity_t pp = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (pp < 0) {
    std::fprintf(stderr, "%s: participant: %s (configuration %s)\n", kProg, dds_strretcode(pp), uri.c_str());
    return 1;
  }
  dds_qos_t* wq = sd::make_qos(qos);
  const bool ok = make_writer(pp, &sensor_msgs_msg_dds__MagneticField__desc, wq, &mag) &&
                  make_writer(pp, &sensor_msgs_msg_dds__Imu__desc, wq, &heading) &&
                  make_writer(pp, &skewmag_msgs_msg_dds__FusionDiagnostics__desc, wq, &diag);
  dds_delete_qos(wq);
  if (!ok) {
    dds_delete(pp);
    return 1;
  }

  sd::catch_stop_signals();

  std::fprintf(stderr, "%s: %s; topics %s %s %s; QoS %s; domain %ld; %s\n", kProg,
               source->description().c_str(), mag.topic_name.c_str(), heading.topic_name.c_str(),
               diag.topic_name.c_str(), sd::describe(qos).c_str(), domain, uri.c_str());

  int rc = 0;
  if (wait_subscribers > 0) {
    const std::int64_t deadline = sd::monotonic_ns() + static_cast<std::int64_t>(wait_timeout * 1e9);
    bool all = false;
    while (!sd::stop_requested() && !(all = [&] {
      for (const Writer* w : {&mag, &heading, &diag})
        if (w->enabled() && matched(*w) < static_cast<uint32_t>(wait_subscribers)) return false;
      return true;
    }())) {
      if (sd::monotonic_ns() > deadline) break;
      dds_sleepfor(DDS_MSECS(10));
    }
    if (!all && !sd::stop_requested()) {
      std::fprintf(stderr, "%s: fewer than %ld subscribers after %.1f s\n", kProg, wait_subscribers, wait_timeout);
      dds_delete(pp);
      return 1;
    }
    // The writer's side of a match comes first; a volatile reader whose side
    // completes later starts at the writer's then-current sample, so give
    // the readers' side time before the first sample.
    if (!sd::stop_requested()) dds_sleepfor(DDS_MSECS(wait_settle_ms));
  }

  sd::MessageBuilder builder(source->builder_config());
  sd::Sample s;
  unsigned long long n = 0;
  double first_t = 0.0, last_t = 0.0;
  const std::int64_t start_ns = sd::monotonic_ns();
  while (!sd::stop_requested() && (count == 0 || n < static_cast<unsigned long long>(count))) {
    const skewmag_status st = source->next(&s);
    if (st == SKEWMAG_ERR_NOT_READY) break;
    if (st != SKEWMAG_OK) {
      std::fprintf(stderr, "%s: %s\n", kProg, source->error().c_str());
      rc = 1;
      break;
    }
    if (n == 0) first_t = s.out.t;
    if (duration > 0 && s.out.t - first_t >= duration) break;
    last_t = s.out.t;
    builder.build(s.set, s.out, source->stamp_base_ns(), n, s.acquired_monotonic_ns);
    write(&mag, &builder.magnetic_field());
    write(&heading, &builder.imu());
    write(&diag, &builder.diagnostics());
    ++n;
    if (print_every > 0 && n % static_cast<unsigned long long>(print_every) == 0)
      std::printf("%llu t=%.3f heading=%.2f status=0x%03X valid=0x%X\n", n - 1, s.out.t, s.out.heading_deg,
                  s.out.status, s.out.valid_mask);
  }
  const double elapsed = static_cast<double>(sd::monotonic_ns() - start_ns) * 1e-9;
  std::fflush(stdout);

  // Give reliable readers the chance to acknowledge the tail (one bound for
  // all writers: a reader that died unannounced never acknowledges).
  if (qos.reliable && linger > 0) {
    const std::int64_t deadline = sd::monotonic_ns() + static_cast<std::int64_t>(linger * 1e9);
    for (const Writer* w : {&mag, &heading, &diag}) {
      const std::int64_t left = deadline - sd::monotonic_ns();
      if (w->enabled() && left > 0) dds_wait_for_acks(w->writer, left);
    }
  }
  const uint32_t readers = diag.enabled() ? matched(diag) : (mag.enabled() ? matched(mag) : 0);
  const unsigned long long errors = mag.errors + heading.errors + diag.errors;
  std::fprintf(stderr,
               "%s: sent %llu samples (mag %llu, heading %llu, diagnostics %llu) in %.3f s (%.0f samples/s), "
               "data time %.3f s, write errors %llu, matched readers %u%s\n",
               kProg, n, mag.sent, heading.sent, diag.sent, elapsed, elapsed > 0 ? static_cast<double>(n) / elapsed : 0.0,
               n ? last_t - first_t : 0.0, errors, readers, sd::stop_requested() ? ", stopped by signal" : "");
  dds_delete(pp);
  return rc;
}

}  // namespace

int main(int argc, char** argv) { return run(argc, argv); }
