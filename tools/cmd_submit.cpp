// `mapalign submit SRC DST`: the client of the distributed pipeline. Publishes both maps and a
// request, waits for the coordinator's result and prints the same JSON as `mapalign align`,
// with the same exit codes; no result within --timeout is exit 5.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

#include "mapalign/interpreter.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

constexpr int kExitTimeout = 5;

struct SubmitFlags {
  std::string src, dst, config, json;
  int domain = 0;
  double timeout_s = 120;
};

std::string JobId() {
  char host[128] = {0};
  gethostname(host, sizeof host - 1);
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  return std::string(host) + ":" + std::to_string(getpid()) + ":" +
         std::to_string(std::chrono::duration_cast<std::chrono::microseconds>(now).count());
}

int RunSubmit(const SubmitFlags& f) {
  using namespace mapalign::wire;
  SetProcessName("mapalign submit");
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed_ms = [&start] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
  };
  const uint64_t max_pixels = options.interpreter().max_pixels();
  const MapImage src = LoadMap(f.src, max_pixels);
  const MapImage dst = LoadMap(f.dst, max_pixels);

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

  // Map ids are the paths as given; the version (content hash) tells versions apart.
  Request r;
  r.job_id = JobId();
  r.src_map_id = f.src;
  r.src_version = ContentVersion(src);
  r.dst_map_id = f.dst;
  r.dst_version = ContentVersion(dst);
  r.config = OptionsToText(options);
  r.timeout_ms = static_cast<uint32_t>(f.timeout_s * 1000);
  r.client = "mapalign submit";
  {
    MapOut a(r.src_map_id, r.src_version, src);
    maps.Write(a.sample());
    if (r.dst_map_id != r.src_map_id || r.dst_version != r.src_version) {
      MapOut b(r.dst_map_id, r.dst_version, dst);
      maps.Write(b.sample());
    }
    RequestOut req(r);
    requests.Write(req.sample());
  }

  // The coordinator fails the job at its timeout; a little grace lets that answer arrive.
  const double deadline_ms = f.timeout_s * 1000 + 2000;
  Limits limits;
  bool got = false;
  Result result;
  while (!got && elapsed_ms() < deadline_ms) {
    waitset.Wait(100);
    results.TakeEach<mapalign_wire_AlignmentResultSample>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data || got || s.job_id == nullptr || r.job_id != s.job_id) return;
          std::string why;
          if (!FromWire(s, limits, &result, &why)) return Drop(kResultsTopic, why);
          got = true;
        });
  }
  if (!got) {
    std::fprintf(stderr,
                 "mapalign: submit timed out after %g s: no result for job '%s' on domain %d "
                 "(is the pipeline running? `mapalign launch --domain %d`)\n",
                 f.timeout_s, r.job_id.c_str(), f.domain, f.domain);
    return kExitTimeout;
  }
  if (result.status == "timeout") {
    std::fprintf(stderr, "mapalign: %s\n", result.error.c_str());
    return kExitTimeout;
  }
  if (result.status == "error") throw Error(result.error_kind, result.error);
  // Total as `align` counts it: from loading the files to the result.
  result.result.times.total_ms = elapsed_ms();
  const std::string json = AlignmentJson(result.result, f.src, f.dst);
  std::printf("%s\n", json.c_str());
  std::fflush(stdout);
  if (!f.json.empty()) WriteTextFile(f.json, json + "\n");
  return result.result.aligned ? kExitOk : kExitNoAlignment;
}

Runner SetupSubmit(CLI::App* cmd) {
  auto f = std::make_shared<SubmitFlags>();
  cmd->add_option("SRC", f->src, "source map (PNG/PGM)")->required();
  cmd->add_option("DST", f->dst, "destination map (PNG/PGM)")->required();
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--domain", f->domain, "DDS domain id of the pipeline")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--timeout", f->timeout_s, "seconds to wait for the result (exit 5 after)")
      ->check(CLI::Range(0.1, 86400.0));
  cmd->add_option("--json", f->json, "also write the JSON result to this file");
  return [f] { return RunSubmit(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(submit,
                             "align SRC to DST on the running DDS pipeline (same JSON as align)",
                             SetupSubmit);

}  // namespace mapalign::cli
