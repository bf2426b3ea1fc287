// `mapalign echo TOPIC`: prints the samples of one topic as they arrive, decoded with the
// generated types of the pipeline (idl/mapalign.idl) or of the ROS 2 messages the fleet uses
// (idl/ros2.idl: OccupancyGrid, TFMessage) into JSON (wire_json.h; large fields as size and
// hash unless --full). A topic of any other type is listed with its type and why its samples
// are not shown: decoding a type from its discovered type information aborts on Debian's
// Cyclone DDS 0.10 for types with string keys, so it is never attempted.
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <set>
#include <thread>

#include "discovery.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "result_json.h"
#include "subcommand.h"
#include "wire_json.h"

namespace mapalign::cli {
namespace {

constexpr int kExitNoTopic = 5;

struct EchoFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  std::string topic;
  int domain = 0;
  bool json = false;
  bool full = false;
  int count = 0;
  double wait_s = 0;
};

// The reader's QoS: the pipeline's own for its topics (what its nodes read with), else what
// every discovered writer offers (a transient-local reader does not match a volatile writer,
// a reliable one no best-effort writer).
wire::TopicQos ReaderQos(const std::string& topic, const std::vector<EndpointInfo>& writers) {
  wire::TopicQos q = wire::QosOf(topic);
  if (!TypeOfPipelineTopic(topic).empty()) return q;
  bool all_latched = !writers.empty();
  for (const EndpointInfo& w : writers) {
    all_latched = all_latched && (w.durability == "transient_local" ||
                                  w.durability == "transient" || w.durability == "persistent");
  }
  q.durability = all_latched ? wire::Durability::kTransientLocal : wire::Durability::kVolatile;
  q.reader_keep_all = true;
  q.liveliness_lease_ms = 0;
  return q;
}

std::string NotShownNote(const std::string& type) {
  return "samples of type " + type +
         " are not shown: mapalign decodes its own types and the ROS 2 OccupancyGrid and "
         "TFMessage only; decoding other types from their discovered type information aborts "
         "on this Cyclone DDS (0.10) for types with string keys (upstream issues #1637, #2185), "
         "so it is not attempted (`mapalign topics` shows their rates)";
}

int RunEcho(const EchoFlags& f) {
  wire::InstallStopHandler();
  wire::EnableSecurity(f.secure, "client");
  wire::Participant participant(f.domain);
  Discovery discovery(participant);
  const double start = wire::NowMs();
  const double wait_ms = f.wait_s > 0 ? f.wait_s * 1000 : 1e300;

  // Which type: ours by the topic's name, anyone else's from its writers (waited for).
  std::string type = TypeOfPipelineTopic(f.topic);
  std::vector<EndpointInfo> writers;
  if (type.empty()) {
    bool said = false;
    while (!wire::StopRequested()) {
      discovery.Poll();
      writers.clear();
      for (const auto& [guid, e] : discovery.endpoints()) {
        if (e.writer && e.topic == f.topic) writers.push_back(e);
      }
      if (!writers.empty()) break;
      if (wire::NowMs() - start > wait_ms) {
        std::set<std::string> seen;
        for (const auto& [guid, e] : discovery.endpoints()) seen.insert(e.topic);
        std::string list;
        for (const std::string& t : seen) list += (list.empty() ? "" : ", ") + t;
        std::fprintf(stderr,
                     "mapalign: no writer on topic '%s' on domain %d within %g s (%s); topics "
                     "seen: %s\n",
                     f.topic.c_str(), f.domain, f.wait_s, CycloneConfigNote().c_str(),
                     list.empty() ? "none" : list.c_str());
        return kExitNoTopic;
      }
      if (!said && wire::NowMs() - start > 2000) {
        std::fprintf(stderr, "mapalign: waiting for a writer on '%s' (domain %d, %s)\n",
                     f.topic.c_str(), f.domain, CycloneConfigNote().c_str());
        said = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (writers.empty()) return kExitOk;  // interrupted
    std::set<std::string> types;
    for (const EndpointInfo& w : writers) types.insert(w.type);
    for (const std::string& t : types) {
      if (DecoderForType(t) != nullptr) type = t;
    }
    if (type.empty()) {
      const std::string first = *types.begin();
      const std::string note = NotShownNote(first);
      if (f.json) {
        std::string owners;
        for (const EndpointInfo& w : writers) {
          owners += (owners.empty() ? "" : ",") + JsonString(discovery.Owner(w));
        }
        std::printf("{\"topic\":%s,\"type\":%s,\"writers\":[%s],\"decoded\":false,\"note\":%s}\n",
                    JsonString(f.topic).c_str(), JsonString(first).c_str(), owners.c_str(),
                    JsonString(note).c_str());
      } else {
        std::printf("%s: type %s, %zu writer(s):\n", f.topic.c_str(), first.c_str(),
                    writers.size());
        for (const EndpointInfo& w : writers) {
          std::printf("    writer %s  %s %s %s%s\n", discovery.Owner(w).c_str(),
                      w.reliability.c_str(), w.durability.c_str(), w.history.c_str(),
                      w.type_info ? "" : " (no type info)");
        }
        std::printf("%s\n", note.c_str());
      }
      std::fflush(stdout);
      return kExitOk;
    }
  }
  const SampleDecoder* decoder = DecoderForType(type);
  wire::Topic topic(participant, decoder->descriptor, f.topic);
  wire::Reader reader(topic, ReaderQos(f.topic, writers));
  wire::WaitSet waitset(participant);
  waitset.Attach(reader);
  if (!f.json && isatty(STDERR_FILENO)) {
    std::fprintf(stderr, "echo: %s (%s) on domain %d, Ctrl-C stops\n", f.topic.c_str(),
                 type.c_str(), f.domain);
  }

  int printed = 0;
  std::set<std::string> warned;  // writers of the topic with another type: never matched
  double next_check = 0;
  while (!wire::StopRequested() && (f.count <= 0 || printed < f.count)) {
    if (wire::NowMs() - start > wait_ms) break;
    waitset.Wait(100);
    if (wire::NowMs() >= next_check) {
      next_check = wire::NowMs() + 1000;
      discovery.Poll();
      for (const auto& [guid, e] : discovery.endpoints()) {
        if (!e.writer || e.topic != f.topic || e.type == type || !warned.insert(guid).second) {
          continue;
        }
        std::fprintf(stderr,
                     "mapalign: echo: the writer of %s on %s has type %s, not %s: its samples "
                     "are not shown\n",
                     discovery.Owner(e).c_str(), f.topic.c_str(), e.type.c_str(), type.c_str());
      }
    }
    for (;;) {
      void* samples[8] = {nullptr};
      dds_sample_info_t infos[8];
      const int n = dds_take(reader.get(), samples, infos, 8, 8);
      if (n <= 0) break;
      for (int i = 0; i < n && (f.count <= 0 || printed < f.count); ++i) {
        if (!infos[i].valid_data) continue;
        std::string body;
        try {
          body = decoder->json(samples[i], f.full);
        } catch (const std::exception& e) {  // never a crash: say what could not be shown
          body = "{\"invalid\":" + JsonString(e.what()) + "}";
        }
        const std::string line =
            "{\"topic\":" + JsonString(f.topic) + ",\"type\":" + JsonString(type) +
            ",\"source_time\":" + JsonNumber(infos[i].source_timestamp * 1e-9) +
            ",\"sample\":" + body + "}";
        std::printf("%s\n", f.json ? line.c_str() : (PrettyJson(line) + "\n").c_str());
        std::fflush(stdout);
        ++printed;
      }
      dds_return_loan(reader.get(), samples, n);
      if (n < 8) break;
    }
  }
  return kExitOk;
}

Runner SetupEcho(CLI::App* cmd) {
  auto f = std::make_shared<EchoFlags>();
  cmd->add_option("TOPIC", f->topic, "topic name (mapalign/results, rt/robot1/map, ...)")
      ->required();
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_flag("--json", f->json, "one JSON object per line (default: indented)");
  cmd->add_flag("--full", f->full,
                "print large fields (pixels, faces, hypotheses, configs) in full");
  cmd->add_option("--count", f->count, "stop after this many samples (0: until Ctrl-C)")
      ->check(CLI::Range(0, 1 << 30));
  cmd->add_option("--wait", f->wait_s,
                  "give up after this many seconds (0: never); exit 5 if no writer of the topic "
                  "was seen")
      ->check(CLI::Range(0.0, 1e6));
  return [f] { return RunEcho(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(echo, "print the samples of a topic as JSON as they arrive",
                             SetupEcho);

}  // namespace mapalign::cli
