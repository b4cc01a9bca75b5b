/* dds_ros_reader: reads rt/imu/mag the way a ROS 2 node (rmw_cyclonedds)
 * would, with types generated from IDL laid out exactly as
 * rosidl_generator_dds_idl writes it (idl/rosidl/, a separate file tree that
 * shares no code with skewmag's own IDL).
 *
 * Checks, each failing the run:
 *   - our local type name is sensor_msgs::msg::dds_::MagneticField_ and the
 *     topic name is rt/imu/mag;
 *   - the remote writer, as discovered (DCPSPublication), has exactly that
 *     topic and type name, RELIABLE, no partition, XCDR1 representation;
 *   - a reader with ROS 2's default profile (RELIABLE, KEEP_LAST 10) and one
 *     with its sensor-data profile (BEST_EFFORT, KEEP_LAST 5) both match it;
 *   - the default-profile reader decodes --count samples, written to CSV in
 *     the subscriber's format for a field-by-field comparison.
 *
 * usage: dds_ros_reader TOPIC COUNT CSV TIMEOUT_S DOMAIN */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "sensor_msgs/msg/dds_/MagneticField_.h"

#define EXPECTED_TYPE "sensor_msgs::msg::dds_::MagneticField_"

static int failures = 0;
static void check(int ok, const char *what) {
  printf("%s: %s\n", ok ? "ok" : "FAIL", what);
  if (!ok) ++failures;
}

static int find_publication(dds_entity_t builtin, const char *topic, dds_time_t deadline) {
  while (dds_time() < deadline) {
    void *buf[16] = {NULL};
    dds_sample_info_t info[16];
    const dds_return_t n = dds_take(builtin, buf, info, 16, 16);
    int found = 0;
    for (dds_return_t i = 0; i < n; ++i) {
      const dds_builtintopic_endpoint_t *ep = buf[i];
      if (!info[i].valid_data || strcmp(ep->topic_name, topic) != 0) continue;
      found = 1;
      printf("discovered writer: topic '%s' type '%s'\n", ep->topic_name, ep->type_name);
      check(strcmp(ep->type_name, EXPECTED_TYPE) == 0, "remote type name is " EXPECTED_TYPE);
      dds_reliability_kind_t rel;
      dds_duration_t blk;
      check(dds_qget_reliability(ep->qos, &rel, &blk) && rel == DDS_RELIABILITY_RELIABLE,
            "remote writer is RELIABLE (matches ROS default and sensor-data readers)");
      uint32_t np = 0;
      char **parts = NULL;
      const int has_part = dds_qget_partition(ep->qos, &np, &parts);
      check(!has_part || np == 0 || (np == 1 && parts[0][0] == '\0'), "remote writer uses no partition");
      for (uint32_t k = 0; k < np; ++k) dds_free(parts[k]);
      dds_free(parts);
      uint32_t nr = 0;
      dds_data_representation_id_t *reps = NULL;
      const int has_rep = dds_qget_data_representation(ep->qos, &nr, &reps);
      check(!has_rep || (nr >= 1 && reps[0] == DDS_DATA_REPRESENTATION_XCDR1), "remote writer offers XCDR1");
      dds_free(reps);
    }
    if (n > 0) dds_return_loan(builtin, buf, n);
    if (found) return 1;
    dds_sleepfor(DDS_MSECS(10));
  }
  return 0;
}

static uint32_t matched(dds_entity_t rd) {
  dds_subscription_matched_status_t s;
  return dds_get_subscription_matched_status(rd, &s) == DDS_RETCODE_OK ? s.current_count : 0;
}

int main(int argc, char **argv) {
  if (argc != 6) {
    fprintf(stderr, "usage: dds_ros_reader TOPIC COUNT CSV TIMEOUT_S DOMAIN\n");
    return 2;
  }
  const char *topic_name = argv[1];
  const long count = strtol(argv[2], NULL, 10);
  const dds_time_t deadline = dds_time() + DDS_SECS(strtol(argv[4], NULL, 10));
  if (!getenv("CYCLONEDDS_URI")) {
    fprintf(stderr, "dds_ros_reader: CYCLONEDDS_URI must name the loopback configuration\n");
    return 2;
  }
  setvbuf(stdout, NULL, _IOLBF, 0);
  FILE *csv = fopen(argv[3], "w");
  if (!csv) return 1;

  const dds_entity_t pp = dds_create_participant((dds_domainid_t)strtoul(argv[5], NULL, 10), NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "dds_ros_reader: participant: %s\n", dds_strretcode(pp));
    return 1;
  }
  check(strcmp(sensor_msgs_msg_dds__MagneticField__desc.m_typename, EXPECTED_TYPE) == 0,
        "rosidl-layout type name is " EXPECTED_TYPE);
  const dds_entity_t topic = dds_create_topic(pp, &sensor_msgs_msg_dds__MagneticField__desc, topic_name, NULL, NULL);
  char name[256] = "", type[256] = "";
  dds_get_name(topic, name, sizeof name);
  dds_get_type_name(topic, type, sizeof type);
  check(strcmp(name, "rt/imu/mag") == 0, "topic name is rt/imu/mag (ROS /imu/mag)");
  check(strcmp(type, EXPECTED_TYPE) == 0, "topic type name is " EXPECTED_TYPE);

  const dds_entity_t builtin = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, NULL, NULL);
  check(find_publication(builtin, topic_name, deadline), "a writer of the topic was discovered");

  /* rmw_qos_profile_default and rmw_qos_profile_sensor_data */
  dds_qos_t *qd = dds_create_qos();
  dds_qset_reliability(qd, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qd, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(qd, DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qd, 1, &xcdr1);
  dds_qos_t *qs = dds_create_qos();
  dds_qset_reliability(qs, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qs, DDS_HISTORY_KEEP_LAST, 5);
  dds_qset_durability(qs, DDS_DURABILITY_VOLATILE);
  dds_qset_data_representation(qs, 1, &xcdr1);
  const dds_entity_t rd = dds_create_reader(pp, topic, qd, NULL);
  const dds_entity_t rs = dds_create_reader(pp, topic, qs, NULL);
  dds_delete_qos(qd);
  dds_delete_qos(qs);
  while ((matched(rd) == 0 || matched(rs) == 0) && dds_time() < deadline) dds_sleepfor(DDS_MSECS(10));
  check(matched(rd) == 1, "ROS default-profile reader (reliable, keep-last 10) matched the writer");
  check(matched(rs) == 1, "ROS sensor-data reader (best-effort, keep-last 5) matched the writer");

  fprintf(csv, "stamp_sec,stamp_nanosec,frame_id,bx_t,by_t,bz_t");
  for (int i = 0; i < 9; ++i) fprintf(csv, ",cov%d", i);
  fprintf(csv, "\n");
  const dds_entity_t ws = dds_create_waitset(pp);
  dds_waitset_attach(ws, rd, rd);
  dds_set_status_mask(rd, DDS_DATA_AVAILABLE_STATUS);
  long got = 0, got_sensor = 0;
  while (got < count && dds_time() < deadline) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(50));
    void *buf[32] = {NULL};
    dds_sample_info_t info[32];
    dds_return_t n;
    while ((n = dds_take(rd, buf, info, 32, 32)) > 0) {
      for (dds_return_t i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        const sensor_msgs_msg_dds__MagneticField_ *m = buf[i];
        fprintf(csv, "%d,%u,%s,%.17g,%.17g,%.17g", m->header_.stamp_.sec_, m->header_.stamp_.nanosec_,
                m->header_.frame_id_, m->magnetic_field_.x_, m->magnetic_field_.y_, m->magnetic_field_.z_);
        for (int k = 0; k < 9; ++k) fprintf(csv, ",%.17g", m->magnetic_field_covariance_[k]);
        fprintf(csv, "\n");
        ++got;
      }
      dds_return_loan(rd, buf, n);
      buf[0] = NULL;
    }
    void *sb[8] = {NULL};
    dds_sample_info_t si[8];
    while ((n = dds_take(rs, sb, si, 8, 8)) > 0) {
      for (dds_return_t i = 0; i < n; ++i) got_sensor += si[i].valid_data ? 1 : 0;
      dds_return_loan(rs, sb, n);
      sb[0] = NULL;
    }
  }
  fclose(csv);
  printf("decoded %ld samples (default profile), %ld (sensor-data profile)\n", got, got_sensor);
  check(got == count, "the default-profile reader decoded every sample asked for");
  check(got_sensor > 0, "the sensor-data reader decoded samples");
  dds_delete(pp);
  return failures ? 1 : 0;
}
