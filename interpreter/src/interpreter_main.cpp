// mapalign-interpreter: map samples -> arrangement samples.
// A request names two map versions and the interpreter options to use; each (map version,
// options) is interpreted once and published TRANSIENT_LOCAL, so every later request, and
// every node that joins later, gets it without interpreting again. Up to --threads maps are
// interpreted at once (default 2: a request's two maps side by side).
#include <cstdio>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <vector>

#include "mapalign/interpreter.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/status.h"

namespace mapalign::wire {
namespace {

constexpr size_t kMapCache = 64;  // map versions kept for future requests, by most recent use
// Arrangements counted as sent (and kept for late joiners), by most recent request: half of
// what every reader caches (256, by most recent use), so that whatever the interpreter does not
// send again is still held by every reader. Counted by publication (first in, first out) they
// outlived the readers' copies of versions requested once while others were revisited, and
// the next job on such a version waited for an arrangement nobody sent (a fleet's lost jobs).
constexpr size_t kPublishedKept = 128;
constexpr size_t kBadVersionsKept = 64;  // map samples whose version is not their content's

struct Pending {
  ArrangementKey key;
  proto::InterpreterOptions options;
  double deadline_ms = 0;
  std::string job_id;
  double start_ms = 0;
};

// Why no map of this version will ever arrive: the sample that claimed it holds other content.
std::string BadVersionError(const std::string& map_id, uint64_t claimed, uint64_t content) {
  char text[200];
  std::snprintf(text, sizeof text,
                "its map sample's version %016llx is not the hash of its content (%016llx: FNV-1a "
                "64 of width, height and pixels, README \"Topics\"), so this version never arrives",
                static_cast<unsigned long long>(claimed), static_cast<unsigned long long>(content));
  (void)map_id;
  return text;
}

int Run(const Args& args) {
  const proto::AlignOptions node_options = NodeOptions(args);
  const int domain = args.GetInt("domain", 0);
  Limits limits;
  limits.max_pixels = node_options.interpreter().max_pixels();
  const int threads = args.GetInt("threads", 2);
  if (threads < 1 || threads > 64) throw Error(Error::Kind::kUsage, "--threads must be 1..64");

  Node node(domain);
  Reader& maps = node.Subscribe(kMapsTopic);
  Reader& requests = node.Subscribe(kRequestsTopic);
  Writer& arrangements = node.Publish(kArrangementsTopic);
  StatusPublisher status(node.participant(), "interpreter", node_options);
  status.SetCapacity(static_cast<uint32_t>(threads));

  std::map<std::pair<std::string, uint64_t>, std::shared_ptr<const MapImage>> map_cache;
  std::vector<std::future<void>> running;
  RecentKeys<std::pair<std::string, uint64_t>> map_order(kMapCache);  // by request or arrival
  RecentKeys<ArrangementKey> published(kPublishedKept);
  NewestPerMap newest(kVersionsPerMap);
  // Unregisters what falls out of `published` (a late joiner does not get it, readers keep
  // their copies) and withdraws a map's versions beyond its newest (readers drop them too); a
  // request for either has it interpreted and sent again.
  auto note_published = [&](const ArrangementKey& key) {
    if (const std::optional<ArrangementKey> old = published.Insert(key)) {
      newest.Forget(*old);
      ArrangementOut gone(*old, std::string());
      arrangements.Unregister(gone.sample());
    }
    if (const std::optional<ArrangementKey> superseded = newest.Note(key)) {
      published.Erase(*superseded);
      ArrangementOut gone(*superseded, std::string());
      arrangements.Dispose(gone.sample());
    }
  };
  std::deque<Pending> pending;
  // (map id, claimed version) -> the content's version, for samples dropped for that.
  std::map<std::pair<std::string, uint64_t>, uint64_t> bad_versions;
  std::deque<std::pair<std::string, uint64_t>> bad_order;
  // An error arrangement for a key that can never be interpreted: the jobs needing it fail at
  // once with the reason instead of timing out.
  auto publish_error = [&](const ArrangementKey& key, const std::string& error) {
    ArrangementOut out(key, error.substr(0, 1000));
    arrangements.Write(out.sample());
    Log("arrangement " + key.ToString() + " not made: " + error);
    note_published(key);
  };
  Log("ready on domain " + std::to_string(domain));

  while (!StopRequested()) {
    node.Wait(running.empty() ? 200 : 5);  // workers are checked often
    maps.TakeEach<mapalign_wire_MapSample>([&](const auto& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Guarded(kMapsTopic, [&] {
        MapImage map;
        std::string why;
        uint64_t content = 0;
        if (!FromWire(s, limits, &map, &why, &content)) {
          Drop(kMapsTopic, why);
          if (content == 0) return;
          const auto claimed = std::make_pair(std::string(s.map_id), s.version);
          if (bad_versions.emplace(claimed, content).second) {
            bad_order.push_back(claimed);
            if (bad_order.size() > kBadVersionsKept) {
              bad_versions.erase(bad_order.front());
              bad_order.pop_front();
            }
          }
          for (auto p = pending.begin(); p != pending.end();) {
            if (p->key.map_id == claimed.first && p->key.version == claimed.second) {
              publish_error(p->key, BadVersionError(claimed.first, claimed.second, content));
              p = pending.erase(p);
            } else {
              ++p;
            }
          }
          return;
        }
        const auto id = std::make_pair(std::string(s.map_id), s.version);
        if (map_cache.count(id)) return;
        Log("map '" + id.first + "' received (" + std::to_string(map.width) + "x" +
            std::to_string(map.height) + ")");
        map_cache.emplace(id, std::make_shared<const MapImage>(std::move(map)));
        if (const auto old = map_order.Insert(id)) map_cache.erase(*old);
      });
    });
    TakeValid<mapalign_wire_AlignmentRequest, Request>(requests, limits, [&](Request&& r) {
      proto::AlignOptions options;
      std::string why;
      if (!OptionsFromText(r.config, &options, &why)) {
        return Drop(kRequestsTopic, "request '" + r.job_id + "': " + why);
      }
      for (const MapRole role : {MapRole::kSource, MapRole::kDestination}) {
        const ArrangementKey key = ArrangementKeyOf(r, options, role);
        const std::string& id = key.map_id;
        const uint64_t version = key.version;
        map_order.Use({id, version});  // a map in use stays, in case it is asked for again
        if (published.Use(key)) continue;
        const auto bad = bad_versions.find({id, version});
        if (bad != bad_versions.end()) {
          publish_error(key, BadVersionError(id, version, bad->second));
          continue;
        }
        bool queued = false;
        for (const Pending& p : pending) queued = queued || p.key == key;
        if (!queued) {
          pending.push_back({key, MapReadingOptions(options.interpreter(), role),
                             NowMs() + r.timeout_ms, r.job_id, NowMs()});
        }
      }
    });

    // Interpret what can be, up to `threads` at once (the reader buffers what arrives meanwhile;
    // DDS writers are thread-safe).
    for (auto f = running.begin(); f != running.end();) {
      if (f->wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        f->get();
        f = running.erase(f);
      } else {
        ++f;
      }
    }
    for (auto it = pending.begin(); it != pending.end() && !StopRequested();) {
      const auto map_it = map_cache.find({it->key.map_id, it->key.version});
      if (map_it == map_cache.end()) {
        if (NowMs() > it->deadline_ms) {
          Log("gave up on map " + it->key.ToString() + " of job '" + it->job_id +
              "': it never arrived");
          it = pending.erase(it);
        } else {
          ++it;
        }
        continue;
      }
      if (running.size() >= static_cast<size_t>(threads)) break;
      running.push_back(std::async(std::launch::async, [&arrangements, &status, key = it->key,
                                                        options = it->options,
                                                        map = map_it->second] {
        const double start = NowMs();
        try {
          const Arrangement a = Interpret(*map, options);
          const double ms = NowMs() - start;
          ArrangementOut out(key, a, ms);
          arrangements.Write(out.sample());
          status.CountResults();
          Log("arrangement " + key.ToString() + " published: " + std::to_string(a.faces.size()) +
              " faces, " + std::to_string(static_cast<int>(ms)) + " ms");
        } catch (const std::exception& e) {  // a bad map must not take the node down
          try {
            ArrangementOut out(key,
                               ("interpretation failed: " + std::string(e.what())).substr(0, 1000));
            arrangements.Write(out.sample());
          } catch (const std::exception&) {
          }
          Log("interpreting map " + key.ToString() + " failed: " + e.what());
        }
      }));
      note_published(it->key);
      it = pending.erase(it);
    }
    status.SetLoad(static_cast<uint32_t>(running.size()));
    std::vector<std::pair<std::string, double>> waiting;
    for (const Pending& p : pending) waiting.emplace_back(p.job_id, p.start_ms);
    status.SetJobs(pending.size(), std::move(waiting));
  }
  for (auto& f : running) f.wait();
  Log("stopping");
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode("mapalign-interpreter", argc, argv, mapalign::wire::Run,
                                 {"config", "domain", "threads"});
}
