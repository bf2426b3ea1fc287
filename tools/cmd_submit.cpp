// `mapalign submit SRC DST`: the client of the distributed pipeline. Publishes both maps and a
// request, waits for the coordinator's result and prints the same JSON as `mapalign align`,
// with the same exit codes; no result within --timeout is exit 5. `--pairs FILE` submits many
// pairs at once (one JSON line each).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "discovery.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

constexpr int kExitTimeout = 5;

struct SubmitFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  std::string src, dst, config, json, pairs, frames;
  int domain = 0;
  double timeout_s = 120;
};

// This client's identity: host, pid and 64 random bits (a pid is reused, a clock repeats).
// Its job ids are this plus "#k": unique per client, so no other client's job is answered.
std::string ClientId() {
  char host[128] = {0};
  gethostname(host, sizeof host - 1);
  std::random_device device;
  char random[24];
  std::snprintf(random, sizeof random, "%08x%08x", device(), device());
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + random;
}

// --pairs FILE: a pair per line, "SRC DST" (whitespace-separated; blank and # lines skipped).
std::vector<std::pair<std::string, std::string>> ReadPairs(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(Error::Kind::kInput, path + ": cannot read the pairs file");
  std::vector<std::pair<std::string, std::string>> pairs;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::string a, b, extra;
    if (!(words >> a) || a[0] == '#') continue;
    if (!(words >> b) || (words >> extra)) {
      throw Error(Error::Kind::kInput,
                  path + ":" + std::to_string(number) + ": expected two map paths, SRC DST");
    }
    pairs.emplace_back(a, b);
  }
  if (pairs.empty()) throw Error(Error::Kind::kInput, path + ": no pairs");
  return pairs;
}

// One job per pair; every distinct map is published once, all requests together, so that a
// batch of pairs runs in parallel on the pipeline (the throughput benchmark's client).
int RunSubmit(const SubmitFlags& f) {
  using namespace mapalign::wire;
  SetProcessName("mapalign submit");
  const bool batch = !f.pairs.empty();
  if (batch == !f.src.empty() || f.src.empty() != f.dst.empty()) {
    throw Error(Error::Kind::kUsage, "submit takes SRC DST or --pairs FILE");
  }
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  wire::EnableSecurity(f.secure.empty() ? options.security().dir() : f.secure, "client");
  const FrameNames frames = ParseFrames(f.frames);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed_ms = [&start] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
  };
  const auto pairs =
      batch ? ReadPairs(f.pairs) : std::vector<std::pair<std::string, std::string>>{{f.src, f.dst}};
  std::map<std::string, std::pair<LoadedMap, uint64_t>> images;  // by path: map, version
  for (const auto& [a, b] : pairs) {
    for (const std::string& path : {a, b}) {
      if (images.count(path)) continue;
      LoadedMap m = LoadMapFile(path, options);
      const uint64_t version = ContentVersion(m.image);
      images.emplace(path, std::make_pair(std::move(m), version));
    }
  }

  Participant participant(f.domain);
  Topic maps_topic(participant, &mapalign_wire_MapSample_desc, kMapsTopic);
  Topic requests_topic(participant, &mapalign_wire_AlignmentRequest_desc, kRequestsTopic);
  Topic results_topic(participant, &mapalign_wire_AlignmentResultSample_desc, kResultsTopic);
  Reader results(results_topic);
  Writer maps(maps_topic);
  Writer requests(requests_topic);
  WaitSet waitset(participant);
  waitset.Attach(results);

  // Write once the pipeline's readers match (bounded: if it is not running, the samples stay
  // available to late joiners, TRANSIENT_LOCAL): a sample written to a matched reader goes out
  // at once, while history for a reader matched later waits for the heartbeat exchange.
  const auto discovery_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  auto left_ms = [&discovery_end] {
    return std::max<int64_t>(0, std::chrono::duration_cast<std::chrono::milliseconds>(
                                    discovery_end - std::chrono::steady_clock::now())
                                    .count());
  };
  maps.WaitMatched(1, left_ms());      // the interpreter
  requests.WaitMatched(3, left_ms());  // interpreter, hypothesizer, coordinator
  while (results.Matched() < 1 && left_ms() > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (requests.Matched() == 0 && results.Matched() == 0) {
    // Nothing of the pipeline answered discovery: say where we looked (a forgotten
    // CYCLONEDDS_URI or another --domain is the usual cause), then wait as asked.
    std::fprintf(stderr,
                 "mapalign: no pipeline node found on domain %d (%s); waiting up to %g s for "
                 "one\n",
                 f.domain, CycloneConfigNote().c_str(), f.timeout_s);
  }

  // Map ids are the paths as given; the version (content hash) tells versions apart.
  for (const auto& [path, image] : images) {
    MapOut out(path, image.second, image.first.image);
    maps.Write(out.sample());
  }
  // The job's options travel with it; this client's credentials directory is nobody's business.
  proto::AlignOptions job_options = options;
  job_options.clear_security();
  // The pair's reading scale travels in its options, chosen here from each map's detail as read.
  std::map<std::string, MapDetail> details;
  auto detail_of = [&](const std::string& path) {
    auto it = details.find(path);
    if (it == details.end()) {
      it =
          details.emplace(path, DetailOf(images.at(path).first.image, options.interpreter())).first;
    }
    return it->second;
  };
  const std::string client = "mapalign submit " + ClientId();
  const std::string job_base = ClientId();
  std::map<std::string, size_t> index_of_job;
  std::vector<std::string> job_ids;
  std::vector<Request> requests_sent;
  for (size_t i = 0; i < pairs.size(); ++i) {
    Request r;
    r.job_id = job_base + "#" + std::to_string(i + 1);
    r.src_map_id = pairs[i].first;
    r.src_version = images.at(pairs[i].first).second;
    r.dst_map_id = pairs[i].second;
    r.dst_version = images.at(pairs[i].second).second;
    const LoadedMap& src = images.at(pairs[i].first).first;
    const LoadedMap& dst = images.at(pairs[i].second).first;
    const proto::AlignOptions job =
        PairOptions(OptionsForFrames(job_options, src.frame, dst.frame), detail_of(pairs[i].first),
                    detail_of(pairs[i].second));
    r.config = OptionsToText(job);
    r.timeout_ms = static_cast<uint32_t>(f.timeout_s * 1000);
    r.client = client;
    RequestOut req(r);
    requests.Write(req.sample());
    index_of_job[r.job_id] = i;
    job_ids.push_back(r.job_id);
    requests_sent.push_back(r);
  }

  // The coordinator fails the job at its timeout; a little grace lets that answer arrive.
  const double deadline_ms = f.timeout_s * 1000 + 2000;
  Limits limits;
  std::vector<std::unique_ptr<Result>> got(pairs.size());
  std::vector<double> done_ms(pairs.size(), 0);
  size_t received = 0;
  while (received < pairs.size() && elapsed_ms() < deadline_ms) {
    waitset.Wait(100);
    results.TakeEach<mapalign_wire_AlignmentResultSample>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data || s.job_id == nullptr) return;
          const auto it = index_of_job.find(s.job_id);
          if (it == index_of_job.end() || got[it->second]) return;
          auto result = std::make_unique<Result>();
          std::string why;
          if (!FromWire(s, limits, result.get(), &why)) return Drop(kResultsTopic, why);
          // Only the answer to this client's request (results echo the request's identity).
          const Request& asked = requests_sent[it->second];
          if (result->client != client || result->src_map_id != asked.src_map_id ||
              result->src_version != asked.src_version || result->dst_map_id != asked.dst_map_id ||
              result->dst_version != asked.dst_version) {
            return;
          }
          got[it->second] = std::move(result);
          done_ms[it->second] = elapsed_ms();
          ++received;
        });
  }

  // Results in the order of the pairs; in a batch, a failed pair is one line on stderr and the
  // exit code is the first non-zero one in that order.
  int exit_code = kExitOk;
  std::string all_json;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string& src = pairs[i].first;
    const std::string& dst = pairs[i].second;
    int code = kExitOk;
    try {
      if (!got[i]) {
        std::fprintf(stderr,
                     "mapalign: submit timed out after %g s: no result for job '%s' (%s -> %s) "
                     "on domain %d, %s (is the pipeline running there? `mapalign launch "
                     "--domain %d`; `mapalign status --domain %d` lists its nodes)\n",
                     f.timeout_s, job_ids[i].c_str(), src.c_str(), dst.c_str(), f.domain,
                     CycloneConfigNote().c_str(), f.domain, f.domain);
        code = kExitTimeout;
      } else if (got[i]->status == "timeout") {
        std::fprintf(stderr, "mapalign: %s\n", got[i]->error.c_str());
        code = kExitTimeout;
      } else if (got[i]->status == "error") {
        throw Error(got[i]->error_kind, got[i]->error);
      } else {
        // Total as `align` counts it: from loading the files to the result.
        got[i]->result.times.total_ms = done_ms[i];
        const std::string json = AlignmentJson(
            got[i]->result, MapsOf(images.at(src).first, images.at(dst).first, frames));
        std::printf("%s\n", json.c_str());
        all_json += json + "\n";
        code = got[i]->result.aligned ? kExitOk : kExitNoAlignment;
      }
    } catch (const Error& e) {
      if (!batch) throw;
      std::fprintf(stderr, "mapalign: %s -> %s: %s\n", src.c_str(), dst.c_str(), e.what());
      code = ExitCodeFor(e.kind());
    }
    if (exit_code == kExitOk) exit_code = code;
  }
  std::fflush(stdout);
  if (!f.json.empty()) WriteTextFile(f.json, all_json);
  return exit_code;
}

Runner SetupSubmit(CLI::App* cmd) {
  auto f = std::make_shared<SubmitFlags>();
  cmd->add_option("SRC", f->src, "source map (PNG/PGM/JPEG, ROS map YAML, SVG)");
  cmd->add_option("DST", f->dst, "destination map (PNG/PGM/JPEG, ROS map YAML, SVG)");
  cmd->add_option("--pairs", f->pairs,
                  "instead of SRC DST: a file of pairs, \"SRC DST\" per line, submitted together "
                  "(one JSON line per pair, in order)");
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--domain", f->domain, "DDS domain id of the pipeline")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_option("--timeout", f->timeout_s, "seconds to wait for the result (exit 5 after)")
      ->check(CLI::Range(0.1, 86400.0));
  cmd->add_option("--json", f->json, "also write the JSON result(s) to this file");
  cmd->add_option("--frames", f->frames,
                  "SRC_FRAME,DST_FRAME: names of the maps' metric frames (default: the maps' own)");
  return [f] { return RunSubmit(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(submit,
                             "align SRC to DST on the running DDS pipeline (same JSON as align)",
                             SetupSubmit);

}  // namespace mapalign::cli
