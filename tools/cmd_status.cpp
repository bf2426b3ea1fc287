// `mapalign status`: the pipeline's health at a glance, from the status sample every node
// publishes (mapalign/status, wire/status.h): which nodes are alive (kind, host, pid, version,
// config hash), scorers with their capacity and load, jobs in flight and their age, results
// per minute and dropped-sample counters per node and reason. A killed node leaves the table
// within its liveliness lease (wire::kStatusLeaseMs).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "discovery.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "result_json.h"
#include "subcommand.h"
#include "wire_json.h"

namespace mapalign::cli {
namespace {

constexpr int kExitNoNode = 5;

struct StatusFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  int domain = 0;
  bool json = false;
  bool follow = false;
  double wait_s = 2;
  double period_s = 1;
  int count = 0;
};

int KindOrder(const std::string& kind) {
  static const char* order[] = {"coordinator", "interpreter", "hypothesizer", "scorer", "fleet"};
  for (int i = 0; i < 5; ++i) {
    if (kind == order[i]) return i;
  }
  return 5;
}

std::vector<const wire::NodeStatusRecord*> Sorted(
    const std::map<std::string, wire::NodeStatusRecord>& nodes) {
  std::vector<const wire::NodeStatusRecord*> v;
  for (const auto& [id, n] : nodes) v.push_back(&n);
  std::sort(v.begin(), v.end(), [](const auto* a, const auto* b) {
    return std::make_pair(KindOrder(a->kind), a->node_id) <
           std::make_pair(KindOrder(b->kind), b->node_id);
  });
  return v;
}

std::string Duration(double s) {
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.1fs", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600),
                  static_cast<int>(s / 60) % 60);
  }
  return buf;
}

std::string StatusJson(const std::map<std::string, wire::NodeStatusRecord>& nodes, int domain) {
  std::string out = "{\"time\":" + JsonNumber(UnixSeconds()) +
                    ",\"domain\":" + std::to_string(domain) + ",\"nodes\":[";
  bool first = true;
  for (const auto* n : Sorted(nodes)) {
    out += (first ? "" : ",") + NodeStatusJson(*n);
    first = false;
  }
  return out + "]}";
}

std::string StatusTable(const std::map<std::string, wire::NodeStatusRecord>& nodes, int domain) {
  std::vector<std::vector<std::string>> rows{{"KIND", "NODE", "HOST", "PID", "VERSION", "CONFIG",
                                              "UP", "LOAD", "JOBS", "OLDEST", "RESULTS/MIN",
                                              "DROPPED"}};
  uint32_t scorers = 0, capacity = 0, load = 0;
  std::string drops;
  for (const auto* n : Sorted(nodes)) {
    uint64_t dropped = 0;
    for (const wire::DropCounter& d : n->drops) {
      dropped += d.count;
      drops += "  " + n->node_id + "  " + d.topic + "  " + std::to_string(d.count) + " x " +
               d.reason + "\n";
    }
    const bool has_capacity = n->capacity > 0;
    if (n->kind == "scorer") {
      ++scorers;
      capacity += n->capacity;
      load += n->load;
    }
    char results[32];
    std::snprintf(results, sizeof results, "%.0f", n->results_per_min);
    rows.push_back(
        {n->kind, n->node_id, n->host, std::to_string(n->pid), n->version, Hex64(n->config_hash),
         Duration(n->uptime_s),
         has_capacity ? std::to_string(n->load) + "/" + std::to_string(n->capacity) : "-",
         std::to_string(n->jobs_in_flight),
         n->oldest_jobs.empty() ? "-" : Duration(n->oldest_jobs.front().second), results,
         std::to_string(dropped)});
  }
  std::vector<size_t> width(rows[0].size(), 0);
  for (const auto& r : rows) {
    for (size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], r[i].size());
  }
  char head[200];
  std::snprintf(head, sizeof head, "domain %d: %zu nodes (%s)\n", domain, nodes.size(),
                CycloneConfigNote().c_str());
  std::string out = head;
  for (const auto& r : rows) {
    std::string line;
    for (size_t i = 0; i < r.size(); ++i) {
      line += r[i] + (i + 1 < r.size() ? std::string(width[i] - r[i].size() + 2, ' ') : "");
    }
    out += line + "\n";
  }
  out += "scorers: " + std::to_string(scorers) + " live, capacity " + std::to_string(capacity) +
         ", load " + std::to_string(load) + "\n";
  for (const auto* n : Sorted(nodes)) {
    if (n->oldest_jobs.empty()) continue;
    out += "oldest jobs of " + n->node_id + ":";
    for (const auto& [job, age] : n->oldest_jobs) out += " " + job + " (" + Duration(age) + ")";
    out += "\n";
  }
  if (!drops.empty()) out += "dropped samples (node, topic, count x reason):\n" + drops;
  return out;
}

int RunStatus(const StatusFlags& f) {
  wire::InstallStopHandler();
  wire::EnableSecurity(f.secure, "client");
  wire::Participant participant(f.domain);
  wire::Topic topic(participant, &mapalign_wire_NodeStatus_desc, wire::kStatusTopic);
  wire::Reader reader(topic);
  wire::WaitSet waitset(participant);
  waitset.Attach(reader);
  std::map<std::string, wire::NodeStatusRecord> nodes;
  const bool terminal = StdoutIsTerminal();
  const bool json = f.json || (f.follow && !terminal);
  double next_print = wire::NowMs() + f.wait_s * 1000;
  int printed = 0;
  while (!wire::StopRequested()) {
    waitset.Wait(50);
    reader.TakeEach<mapalign_wire_NodeStatus>([&](const auto& s, const dds_sample_info_t& info) {
      // Liveliness lost (killed) or the node stopped: it leaves the table.
      if (info.instance_state != DDS_IST_ALIVE) {
        if (s.node_id != nullptr) nodes.erase(s.node_id);
        return;
      }
      if (!info.valid_data) return;
      wire::NodeStatusRecord r;
      std::string why;
      if (!wire::FromWire(s, wire::Limits(), &r, &why)) return wire::Drop(wire::kStatusTopic, why);
      nodes[r.node_id] = std::move(r);
    });
    const double now = wire::NowMs();
    if (now < next_print) continue;
    if (json) {
      std::printf("%s\n", StatusJson(nodes, f.domain).c_str());
    } else {
      if (f.follow) std::printf("\033[H\033[2J");
      std::printf("%s", StatusTable(nodes, f.domain).c_str());
    }
    std::fflush(stdout);
    ++printed;
    if (!f.follow) {
      if (nodes.empty()) {
        std::fprintf(stderr, "mapalign: no mapalign node on domain %d within %g s (%s)\n", f.domain,
                     f.wait_s, CycloneConfigNote().c_str());
        return kExitNoNode;
      }
      break;
    }
    if (f.count > 0 && printed >= f.count) break;
    next_print = now + f.period_s * 1000;
  }
  return kExitOk;
}

Runner SetupStatus(CLI::App* cmd) {
  auto f = std::make_shared<StatusFlags>();
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_flag("--json", f->json, "one JSON object (per refresh with --follow)");
  cmd->add_flag("--follow", f->follow,
                "keep a live table (JSON lines when stdout is not a terminal), until Ctrl-C");
  cmd->add_option("--wait", f->wait_s,
                  "seconds to collect before printing (exit 5 if no node was seen)")
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--period", f->period_s, "with --follow: seconds between refreshes")
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--count", f->count, "with --follow: stop after this many refreshes (0: never)");
  return [f] { return RunStatus(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(status, "the pipeline's nodes: alive, load, jobs, results/min, drops",
                             SetupStatus);

}  // namespace mapalign::cli
