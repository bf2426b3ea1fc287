// A participant of its own, on the plain Cyclone C API (none of mapalign's DDS code), for the
// security tests: with no credentials it is the rogue laptop on the robot network; with
// --secure ENCLAVE it is a holder of some identity (a valid one with the wrong role, or one
// from another CA). For every action it prints one line and keeps going:
//
//   security_probe --domain N [--secure ENCLAVE] [--wait-ms MS] ACTION...
//   ACTION: write:TOPIC  creates a writer on TOPIC and writes a plausible sample every 50 ms
//                        (TOPIC: a mapalign/* topic or a ROS 2 robot's rt/<ns>/map)
//           read:TOPIC   creates a reader on TOPIC and counts the samples it receives
//   prints  "write TOPIC rc=<creation return code> matched=<readers matched at the end>"
//           "read TOPIC rc=<rc> matched=<writers matched> samples=<samples received>"
//
// rc is 0 when the entity was created, a DDS return code otherwise (-13: not allowed by
// security). Exit 0 unless the participant itself cannot be created (exit 1, "participant
// rc=<rc>").
#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "mapalign.h"
#include "ros2.h"

namespace {

struct Action {
  bool write = false;
  std::string topic;
  dds_entity_t entity = 0;
  dds_return_t rc = 0;
  long samples = 0;
};

const dds_topic_descriptor_t* DescriptorOf(const std::string& topic) {
  if (topic == "mapalign/maps") return &mapalign_wire_MapSample_desc;
  if (topic == "mapalign/requests") return &mapalign_wire_AlignmentRequest_desc;
  if (topic == "mapalign/work" || topic == "mapalign/hypotheses") {
    return &mapalign_wire_HypothesisBatch_desc;
  }
  if (topic == "mapalign/scores") return &mapalign_wire_ScoreBatch_desc;
  if (topic == "mapalign/results") return &mapalign_wire_AlignmentResultSample_desc;
  if (topic == "mapalign/arrangements") return &mapalign_wire_ArrangementSample_desc;
  if (topic == "mapalign/status") return &mapalign_wire_NodeStatus_desc;
  // A ROS 2 robot's map (rt/<ns>/map).
  if (topic.rfind("rt/", 0) == 0 && topic.size() > 7 && topic.substr(topic.size() - 4) == "/map") {
    return &nav_msgs_msg_dds__OccupancyGrid__desc;
  }
  return nullptr;
}

char kEmpty[] = "";
char kRogue[] = "rogue";
char kJob[] = "rogue#1";
char kStar[] = "*";

// Writes one plausible sample of the topic's type: a job, a map, a result that would be taken
// if it arrived.
dds_return_t WriteOne(dds_entity_t writer, const std::string& topic) {
  if (topic == "mapalign/maps") {
    static unsigned char pixels[64];
    std::memset(pixels, 255, sizeof pixels);
    mapalign_wire_MapSample s{};
    s.map_id = kRogue;
    s.width = 8;
    s.height = 8;
    s.pixels._buffer = pixels;
    s.pixels._length = s.pixels._maximum = 64;
    return dds_write(writer, &s);
  }
  if (topic == "mapalign/requests") {
    mapalign_wire_AlignmentRequest s{};
    s.job_id = kJob;
    s.src_map_id = kRogue;
    s.dst_map_id = kRogue;
    s.config = kEmpty;
    s.timeout_ms = 1000;
    s.client = kRogue;
    return dds_write(writer, &s);
  }
  if (topic == "mapalign/work" || topic == "mapalign/hypotheses") {
    mapalign_wire_HypothesisBatch s{};
    s.job_id = kJob;
    s.round = 1;
    s.batch_count = 1;
    s.scorer_id = kStar;
    s.src_map_id = kRogue;
    s.dst_map_id = kRogue;
    s.error = kEmpty;
    return dds_write(writer, &s);
  }
  if (topic == "mapalign/scores") {
    mapalign_wire_ScoreBatch s{};
    s.job_id = kJob;
    s.round = 1;
    s.scorer_id = kRogue;
    s.error = kEmpty;
    return dds_write(writer, &s);
  }
  if (topic == "mapalign/results") {
    static double matrix[6] = {1, 0, 0, 0, 1, 0};
    mapalign_wire_AlignmentResultSample s{};
    s.job_id = kJob;
    s.client = kRogue;
    s.status = const_cast<char*>("ok");
    s.error = kEmpty;
    s.aligned = true;
    s.reason = kEmpty;
    s.matrix._buffer = matrix;
    s.matrix._length = s.matrix._maximum = 6;
    s.score = 1;
    return dds_write(writer, &s);
  }
  if (topic.rfind("rt/", 0) == 0) {  // an 8 x 8 occupancy grid, all free
    static int8_t cells[64] = {0};
    static char frame[] = "map";
    nav_msgs_msg_dds__OccupancyGrid_ s{};
    s.header.frame_id = frame;
    s.info.resolution = 0.05f;
    s.info.width = s.info.height = 8;
    s.info.origin.orientation.w = 1;
    s.data._buffer = cells;
    s.data._length = s.data._maximum = 64;
    return dds_write(writer, &s);
  }
  return DDS_RETCODE_BAD_PARAMETER;
}

std::string Fragment(const std::string& dir) {
  auto uri = [&dir](const char* name) { return "file:" + dir + "/" + name; };
  return "<CycloneDDS><Domain Id=\"any\"><Security><Authentication><IdentityCertificate>" +
         uri("cert.pem") + "</IdentityCertificate><IdentityCA>" + uri("identity_ca.cert.pem") +
         "</IdentityCA><PrivateKey>" + uri("key.pem") +
         "</PrivateKey></Authentication><AccessControl><Governance>" + uri("governance.p7s") +
         "</Governance><PermissionsCA>" + uri("permissions_ca.cert.pem") +
         "</PermissionsCA><Permissions>" + uri("permissions.p7s") +
         "</Permissions></AccessControl></Security></Domain></CycloneDDS>";
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 0, wait_ms = 2000;
  std::string secure;
  std::vector<Action> actions;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--domain" && i + 1 < argc) {
      domain = std::atoi(argv[++i]);
    } else if (a == "--secure" && i + 1 < argc) {
      secure = argv[++i];
    } else if (a == "--wait-ms" && i + 1 < argc) {
      wait_ms = std::atoi(argv[++i]);
    } else if (a.rfind("write:", 0) == 0 || a.rfind("read:", 0) == 0) {
      Action act;
      act.write = a[0] == 'w';
      act.topic = a.substr(a.find(':') + 1);
      if (!DescriptorOf(act.topic)) {
        std::fprintf(stderr, "security_probe: no type for %s\n", act.topic.c_str());
        return 2;
      }
      actions.push_back(act);
    } else {
      std::fprintf(stderr, "usage: security_probe --domain N [--secure DIR] ACTION...\n");
      return 2;
    }
  }
  dds_entity_t secure_domain = 0;
  if (!secure.empty()) {
    const char* env = std::getenv("CYCLONEDDS_URI");
    const std::string config = (env && *env ? std::string(env) + "," : "") + Fragment(secure);
    const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(domain), config.c_str());
    if (d < 0) {
      std::printf("participant rc=%d\n", static_cast<int>(d));
      return 1;
    }
    secure_domain = d;
  }
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  if (participant < 0) {
    std::printf("participant rc=%d\n", static_cast<int>(participant));
    return 1;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  // Its readers never hear its own writers.
  dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PARTICIPANT);
  for (Action& act : actions) {
    const dds_entity_t topic =
        dds_create_topic(participant, DescriptorOf(act.topic), act.topic.c_str(), nullptr, nullptr);
    if (topic < 0) {
      act.rc = topic;
      continue;
    }
    act.entity = act.write ? dds_create_writer(participant, topic, qos, nullptr)
                           : dds_create_reader(participant, topic, qos, nullptr);
    if (act.entity < 0) act.rc = act.entity;
  }
  dds_delete_qos(qos);
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  while (std::chrono::steady_clock::now() < end) {
    for (Action& act : actions) {
      if (act.rc != 0) continue;
      if (act.write) {
        (void)WriteOne(act.entity, act.topic);
        continue;
      }
      void* samples[16] = {nullptr};
      dds_sample_info_t infos[16];
      const int n = dds_take(act.entity, samples, infos, 16, 16);
      for (int k = 0; k < n; ++k) act.samples += infos[k].valid_data ? 1 : 0;
      if (n > 0) dds_return_loan(act.entity, samples, n);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const Action& act : actions) {
    uint32_t matched = 0;
    if (act.rc == 0 && act.write) {
      dds_publication_matched_status_t st{};
      if (dds_get_publication_matched_status(act.entity, &st) == 0) matched = st.current_count;
    } else if (act.rc == 0) {
      dds_subscription_matched_status_t st{};
      if (dds_get_subscription_matched_status(act.entity, &st) == 0) matched = st.current_count;
    }
    if (act.write) {
      std::printf("write %s rc=%d matched=%u\n", act.topic.c_str(), static_cast<int>(act.rc),
                  matched);
    } else {
      std::printf("read %s rc=%d matched=%u samples=%ld\n", act.topic.c_str(),
                  static_cast<int>(act.rc), matched, act.samples);
    }
  }
  std::fflush(stdout);
  dds_delete(participant);
  // Before the end of the process: the domain's threads still encrypt while it goes, and
  // OpenSSL is gone once exit handlers have run.
  if (secure_domain > 0) dds_delete(secure_domain);
  return 0;
}
