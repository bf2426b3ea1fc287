// `mapalign topics`: every topic on a domain (the pipeline's, ROS 2 `rt/...` ones, anyone's)
// from the built-in discovery topics, with type name, writers and readers (host, process,
// QoS), whether type information is published, and the sample rate and bytes/s measured
// while it runs (discovery.h: TrafficMeter). `--follow` keeps a live table on a terminal and
// prints one JSON line per refresh when stdout is not one.
#include <algorithm>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <thread>
#include <tuple>

#include "discovery.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct TopicsFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  int domain = 0;
  bool follow = false;
  bool json = false;
  double wait_s = 2;
  double period_s = 1;
  double window_s = 5;
  int count = 0;
  bool rates = true;
};

// The meters of one topic (one per type and key kind its writers use) and their totals over
// time, for rates over a sliding window.
struct Traffic {
  std::map<std::pair<std::string, bool>, std::unique_ptr<TrafficMeter>> meters;
  std::deque<std::tuple<double, uint64_t, uint64_t>> history;  // ms, samples, bytes
  std::string error;
  uint64_t samples() const {
    uint64_t n = 0;
    for (const auto& [k, m] : meters) n += m->samples();
    return n;
  }
  uint64_t bytes() const {
    uint64_t n = 0;
    for (const auto& [k, m] : meters) n += m->bytes();
    return n;
  }
};

struct TopicView {
  std::string name;
  std::set<std::string> types;
  std::vector<const EndpointInfo*> writers, readers;
  std::string type_info;  // "yes", "no", "partly"
  double samples_per_s = 0, bytes_per_s = 0, window_s = 0;
  uint64_t samples = 0, bytes = 0;
  bool measured = false;
  std::string note;
};

std::vector<TopicView> Views(const Discovery& discovery, std::map<std::string, Traffic>& traffic,
                             double now_ms, double window_ms) {
  std::map<std::string, TopicView> by_topic;
  for (const auto& [guid, e] : discovery.endpoints()) {
    TopicView& v = by_topic[e.topic];
    v.name = e.topic;
    v.types.insert(e.type);
    (e.writer ? v.writers : v.readers).push_back(&e);
  }
  std::vector<TopicView> views;
  for (auto& [name, v] : by_topic) {
    size_t with = 0, all = v.writers.size() + v.readers.size();
    for (const auto* list : {&v.writers, &v.readers}) {
      for (const EndpointInfo* e : *list) with += e->type_info;
    }
    v.type_info = with == all ? "yes" : with == 0 ? "no" : "partly";
    const auto t = traffic.find(name);
    if (t != traffic.end() && !t->second.meters.empty()) {
      Traffic& tr = t->second;
      v.measured = true;
      v.samples = tr.samples();
      v.bytes = tr.bytes();
      while (tr.history.size() > 1 && now_ms - std::get<0>(tr.history[1]) >= window_ms) {
        tr.history.pop_front();
      }
      const auto& [t0, s0, b0] = tr.history.front();
      v.window_s = (now_ms - t0) / 1000;
      if (v.window_s > 0) {
        v.samples_per_s = static_cast<double>(v.samples - s0) / v.window_s;
        v.bytes_per_s = static_cast<double>(v.bytes - b0) / v.window_s;
      }
      if (!tr.error.empty()) v.note = tr.error;
    } else if (v.writers.empty()) {
      v.note = "no writer";
    } else if (t == traffic.end()) {
      v.note = "not measured";
    } else if (t != traffic.end()) {
      v.note = t->second.error;
    }
    views.push_back(std::move(v));
  }
  return views;
}

std::string EndpointJson(const Discovery& d, const EndpointInfo& e) {
  const ParticipantInfo* p = d.ParticipantOf(e);
  std::string out =
      "{\"host\":" + JsonString(p ? p->host : "") +
      ",\"process\":" + JsonString(p ? p->process : "") +
      ",\"pid\":" + std::to_string(p ? p->pid : 0) + ",\"guid\":" + JsonString(e.guid) +
      ",\"type\":" + JsonString(e.type) + ",\"keyed\":" + (e.keyed ? "true" : "false") +
      ",\"reliability\":" + JsonString(e.reliability) +
      ",\"durability\":" + JsonString(e.durability) + ",\"history\":" + JsonString(e.history);
  if (e.liveliness_lease_ms >= 0) {
    out += ",\"liveliness_lease_ms\":" + std::to_string(e.liveliness_lease_ms);
  }
  return out + ",\"type_info\":" + (e.type_info ? "true" : "false") + "}";
}

std::string ViewsJson(const Discovery& d, const std::vector<TopicView>& views, int domain) {
  std::string out = "{\"time\":" + JsonNumber(UnixSeconds()) +
                    ",\"domain\":" + std::to_string(domain) + ",\"topics\":[";
  for (size_t i = 0; i < views.size(); ++i) {
    const TopicView& v = views[i];
    out += (i ? ",{" : "{") + std::string("\"topic\":") + JsonString(v.name) + ",\"types\":[";
    size_t k = 0;
    for (const std::string& t : v.types) out += (k++ ? "," : "") + JsonString(t);
    out += "],\"type_info\":" + JsonString(v.type_info) + ",\"writers\":[";
    for (size_t w = 0; w < v.writers.size(); ++w)
      out += (w ? "," : "") + EndpointJson(d, *v.writers[w]);
    out += "],\"readers\":[";
    for (size_t r = 0; r < v.readers.size(); ++r)
      out += (r ? "," : "") + EndpointJson(d, *v.readers[r]);
    out += "],\"measured\":" + std::string(v.measured ? "true" : "false");
    if (v.measured) {
      out += ",\"window_s\":" + JsonNumber(v.window_s) +
             ",\"samples_per_s\":" + JsonNumber(v.samples_per_s) +
             ",\"bytes_per_s\":" + JsonNumber(v.bytes_per_s) +
             ",\"samples\":" + std::to_string(v.samples) + ",\"bytes\":" + std::to_string(v.bytes);
    }
    if (!v.note.empty()) out += ",\"note\":" + JsonString(v.note);
    out += "}";
  }
  return out + "]}";
}

std::string Pad(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}
std::string PadLeft(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

std::string ViewsTable(const Discovery& d, const std::vector<TopicView>& views, int domain,
                       double measured_s) {
  char head[200];
  std::snprintf(head, sizeof head, "domain %d: %zu topics, rates over the last %.1f s (%s)\n",
                domain, views.size(), measured_s, CycloneConfigNote().c_str());
  std::string out = head;
  size_t wt = 5, wy = 4;
  for (const TopicView& v : views) {
    wt = std::max(wt, v.name.size());
    for (const std::string& t : v.types) wy = std::max(wy, t.size());
  }
  out += Pad("TOPIC", wt) + "  " + Pad("TYPE", wy) +
         "  WRITERS  READERS  TYPEINFO  SAMPLES/S     BYTES/S\n";
  for (const TopicView& v : views) {
    std::string types;
    for (const std::string& t : v.types) types += (types.empty() ? "" : ",") + t;
    char rate[32] = "-";
    if (v.measured) std::snprintf(rate, sizeof rate, "%.1f", v.samples_per_s);
    out += Pad(v.name, wt) + "  " + Pad(types, wy) + "  " +
           PadLeft(std::to_string(v.writers.size()), 7) + "  " +
           PadLeft(std::to_string(v.readers.size()), 7) + "  " + Pad(v.type_info, 8) + "  " +
           PadLeft(rate, 9) + "  " +
           PadLeft(v.measured ? HumanBytes(v.bytes_per_s) + "/s" : "-", 10) +
           (v.note.empty() ? "" : "  (" + v.note + ")") + "\n";
    for (const auto* list : {&v.writers, &v.readers}) {
      for (const EndpointInfo* e : *list) {
        out += "    " + std::string(e->writer ? "writer " : "reader ") + d.Owner(*e) + "  " +
               e->reliability + " " + e->durability + " " + e->history;
        if (e->liveliness_lease_ms >= 0) {
          out += " lease " + std::to_string(e->liveliness_lease_ms) + "ms";
        }
        if (v.types.size() > 1) out += " type " + e->type;
        out += e->type_info ? "" : " (no type info)";
        out += "\n";
      }
    }
  }
  return out;
}

int RunTopics(const TopicsFlags& f) {
  wire::InstallStopHandler();
  wire::EnableSecurity(f.secure, "client");
  wire::Participant participant(f.domain);
  Discovery discovery(participant);
  std::map<std::string, Traffic> traffic;
  const bool terminal = StdoutIsTerminal();
  const bool json = f.json || (f.follow && !terminal);
  const double start = wire::NowMs();
  double next_print = start + (f.follow ? std::min(f.wait_s, f.period_s) : f.wait_s) * 1000;
  double last_sample = 0;
  int printed = 0;
  while (!wire::StopRequested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    discovery.Poll();
    // A meter per topic and (type, key kind) of its writers, from the first sight on.
    for (const auto& [guid, e] : discovery.endpoints()) {
      if (!e.writer || !f.rates) continue;
      Traffic& t = traffic[e.topic];
      auto& meter = t.meters[{e.type, e.keyed}];
      if (meter) continue;
      meter = std::make_unique<TrafficMeter>(participant, e.topic, e.type, e.keyed);
      if (!meter->ok()) {
        t.error = "not measured: " + meter->error();
        meter.reset();
        t.meters.erase({e.type, e.keyed});
        continue;
      }
      if (t.history.empty()) t.history.emplace_back(wire::NowMs(), 0, 0);
    }
    const double now = wire::NowMs();
    for (auto& [name, t] : traffic) {
      for (auto& [key, m] : t.meters) m->Poll();
      // Totals every 100 ms: the sliding window's points.
      if (!t.meters.empty() && now - last_sample >= 100)
        t.history.emplace_back(now, t.samples(), t.bytes());
    }
    if (now - last_sample >= 100) last_sample = now;
    if (now < next_print) continue;
    const double window_ms = f.follow ? f.window_s * 1000 : 1e300;
    const std::vector<TopicView> views = Views(discovery, traffic, now, window_ms);
    const double measured_s = std::min((now - start) / 1000, f.follow ? f.window_s : 1e300);
    if (json) {
      std::printf("%s\n", ViewsJson(discovery, views, f.domain).c_str());
    } else {
      if (f.follow) std::printf("\033[H\033[2J");
      std::printf("%s", ViewsTable(discovery, views, f.domain, measured_s).c_str());
    }
    std::fflush(stdout);
    if (views.empty() && !f.follow) {
      std::fprintf(stderr, "mapalign: no topic seen on domain %d within %g s (%s)\n", f.domain,
                   f.wait_s, CycloneConfigNote().c_str());
    }
    ++printed;
    if (!f.follow || (f.count > 0 && printed >= f.count)) break;
    next_print = now + f.period_s * 1000;
  }
  return kExitOk;
}

Runner SetupTopics(CLI::App* cmd) {
  auto f = std::make_shared<TopicsFlags>();
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_flag("--follow", f->follow,
                "keep a live table (JSON lines when stdout is not a terminal), until Ctrl-C");
  cmd->add_flag("--json", f->json, "one JSON object (per refresh with --follow)");
  cmd->add_option("--wait", f->wait_s, "seconds of discovery and measuring before the first print")
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--period", f->period_s, "with --follow: seconds between refreshes")
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--window", f->window_s, "with --follow: seconds the rates are measured over")
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--count", f->count, "with --follow: stop after this many refreshes (0: never)");
  cmd->add_flag("--no-rates{false}", f->rates,
                "do not measure rates (measuring subscribes to every topic: each writer then "
                "sends this process a copy of every sample)");
  return [f] { return RunTopics(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(topics,
                             "list every topic on a domain: type, writers, readers, QoS, rates",
                             SetupTopics);

}  // namespace mapalign::cli
