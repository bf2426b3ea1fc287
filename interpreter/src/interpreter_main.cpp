// mapalign-interpreter: map samples -> arrangement samples.
// A request names two map versions and the interpreter options to use; each (map version,
// options) is interpreted once and published TRANSIENT_LOCAL, so every later request, and
// every node that joins later, gets it without interpreting again. Up to --threads maps are
// interpreted at once (default 2: a request's two maps side by side).
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "mapalign/interpreter.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"

namespace mapalign::wire {
namespace {

constexpr size_t kMapCache = 64;        // map versions kept for future requests
constexpr size_t kPublishedKept = 256;  // arrangements kept for late joiners

struct Pending {
  ArrangementKey key;
  proto::InterpreterOptions options;
  double deadline_ms = 0;
  std::string job_id;
};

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

  std::map<std::pair<std::string, uint64_t>, std::shared_ptr<const MapImage>> map_cache;
  std::vector<std::future<void>> running;
  std::deque<std::pair<std::string, uint64_t>> map_order;
  std::set<ArrangementKey> published;
  std::deque<ArrangementKey> published_order;
  std::deque<Pending> pending;
  Log("ready on domain " + std::to_string(domain));

  while (!StopRequested()) {
    node.Wait(running.empty() ? 200 : 5);  // workers are checked often
    maps.TakeEach<mapalign_wire_MapSample>([&](const auto& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Guarded(kMapsTopic, [&] {
        MapImage map;
        std::string why;
        if (!FromWire(s, limits, &map, &why)) return Drop(kMapsTopic, why);
        const auto id = std::make_pair(std::string(s.map_id), s.version);
        if (map_cache.count(id)) return;
        Log("map '" + id.first + "' received (" + std::to_string(map.width) + "x" +
            std::to_string(map.height) + ")");
        map_cache.emplace(id, std::make_shared<const MapImage>(std::move(map)));
        map_order.push_back(id);
        if (map_order.size() > kMapCache) {
          map_cache.erase(map_order.front());
          map_order.pop_front();
        }
      });
    });
    TakeValid<mapalign_wire_AlignmentRequest, Request>(requests, limits, [&](Request&& r) {
      proto::AlignOptions options;
      std::string why;
      if (!OptionsFromText(r.config, &options, &why)) {
        return Drop(kRequestsTopic, "request '" + r.job_id + "': " + why);
      }
      const uint64_t config = InterpreterConfigVersion(options.interpreter());
      for (const auto& [id, version] : {std::make_pair(r.src_map_id, r.src_version),
                                        std::make_pair(r.dst_map_id, r.dst_version)}) {
        const ArrangementKey key{id, version, config};
        if (published.count(key)) continue;
        bool queued = false;
        for (const Pending& p : pending) queued = queued || p.key == key;
        if (!queued)
          pending.push_back({key, options.interpreter(), NowMs() + r.timeout_ms, r.job_id});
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
      running.push_back(std::async(std::launch::async, [&arrangements, key = it->key,
                                                        options = it->options,
                                                        map = map_it->second] {
        const double start = NowMs();
        try {
          const Arrangement a = Interpret(*map, options);
          const double ms = NowMs() - start;
          ArrangementOut out(key, a, ms);
          arrangements.Write(out.sample());
          Log("arrangement " + key.ToString() + " published: " + std::to_string(a.faces.size()) +
              " faces, " + std::to_string(static_cast<int>(ms)) + " ms");
        } catch (const std::exception& e) {  // a bad map must not take the node down
          try {
            ArrangementOut out(key, std::string(e.what()).substr(0, 1000));
            arrangements.Write(out.sample());
          } catch (const std::exception&) {
          }
          Log("interpreting map " + key.ToString() + " failed: " + e.what());
        }
      }));
      published.insert(it->key);
      published_order.push_back(it->key);
      if (published_order.size() > kPublishedKept) {
        ArrangementOut old(published_order.front(), std::string());
        arrangements.Unregister(old.sample());
        published.erase(published_order.front());
        published_order.pop_front();
      }
      it = pending.erase(it);
    }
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
