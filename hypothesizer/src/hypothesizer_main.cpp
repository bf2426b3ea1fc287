// mapalign-hypothesizer: a request + the arrangements of its two maps -> the generated
// hypothesis set, published as round-0 batches (ids stable: the generation order) for the
// coordinator, which plans and distributes the scoring.
#include <algorithm>
#include <deque>
#include <map>
#include <memory>
#include <set>

#include "mapalign/hypothesizer.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/status.h"

namespace mapalign::wire {
namespace {

// As many as the interpreter keeps published (its kPublishedKept) and the scorers and the
// coordinator cache: the interpreter sends an arrangement once, so one evicted here while the
// interpreter deems it sent stalls every later job on that map version until its timeout (a
// fleet whose robots revisit 160 versions did, at 64).
constexpr size_t kArrangementCache = 256;
constexpr size_t kHypothesesPerBatch = 20000;  // ~1.2 MB per sample
constexpr size_t kJobsRemembered = 4096;       // finished job ids, so a repeat is ignored
// Jobs whose round-0 batches stay published while their result has not been seen (a result
// lost with its coordinator): beyond this the oldest are withdrawn, so the set stays bounded.
constexpr size_t kPublishedJobs = 4096;
// Every face pair makes 4 hypotheses: arrangements of hostile (or absurd) size are refused
// before the set is allocated (an office has tens of faces, a large floor hundreds).
constexpr uint64_t kMaxFacePairs = 4000000;

// What was published for a job, to unregister once its result is out.
struct Published {
  std::string client;
  std::vector<Batch> keys;
};

struct Job {
  Request request;
  proto::AlignOptions options;
  ArrangementKey src, dst;
  double deadline_ms = 0;
  double start_ms = 0;
};

int Run(const Args& args) {
  ReleaseFreedMemoryBeyond(kFreedMemoryKept);
  const proto::AlignOptions node_options = NodeOptions(args);
  const int domain = args.GetInt("domain", 0);
  Limits limits;
  limits.max_pixels = node_options.interpreter().max_pixels();

  Node node(domain);
  Reader& requests = node.Subscribe(kRequestsTopic);
  Reader& arrangements = node.Subscribe(kArrangementsTopic);
  Reader& results = node.Subscribe(kResultsTopic);
  Writer& hypotheses = node.Publish(kHypothesesTopic);
  StatusPublisher status(node.participant(), "hypothesizer", node_options);

  ArrangementCache cache(kArrangementCache);
  std::map<std::string, Job> jobs;
  std::set<std::string> done;
  std::deque<std::string> done_order;
  KeySlots<BatchId> slots;                     // of the published batches
  std::map<std::string, Published> published;  // by job id
  std::deque<std::string> published_order;     // job ids, oldest first (some already erased)
  auto withdraw = [&](std::map<std::string, Published>::iterator it) {
    for (Batch b : it->second.keys) {
      if (!slots.Release(IdOf(b), &b.slot)) continue;
      BatchOut key(b);
      hypotheses.Unregister(key.sample());
    }
    published.erase(it);
  };
  Log("ready on domain " + std::to_string(domain));

  auto remember_done = [&](const std::string& job_id) {
    if (!done.insert(job_id).second) return;
    done_order.push_back(job_id);
    if (done_order.size() > kJobsRemembered) {
      done.erase(done_order.front());
      done_order.pop_front();
    }
  };

  while (!StopRequested()) {
    node.Wait(200);
    TakeValid<mapalign_wire_AlignmentRequest, Request>(requests, limits, [&](Request&& r) {
      Job job;
      job.request = std::move(r);
      std::string why;
      if (!OptionsFromText(job.request.config, &job.options, &why)) {
        return Drop(kRequestsTopic, "request '" + job.request.job_id + "': " + why);
      }
      const Request& q = job.request;
      if (done.count(q.job_id) || jobs.count(q.job_id)) return;
      job.src = ArrangementKeyOf(q, job.options, MapRole::kSource);
      job.dst = ArrangementKeyOf(q, job.options, MapRole::kDestination);
      job.deadline_ms = NowMs() + q.timeout_ms;
      job.start_ms = NowMs();
      const std::string id = q.job_id;
      jobs.emplace(id, std::move(job));
    });
    TakeArrangements(
        arrangements, limits,
        [&](ArrangementIn&& in) {
          // Kept whole: besides faces, image sizes and wall points, the walls' correlation
          // reads the free points (the source's open space), so the hypotheses are align's.
          cache.Add(std::make_shared<const ArrangementIn>(std::move(in)));
        },
        [&](const ArrangementKey& key) { cache.Erase(key); });
    TakeValid<mapalign_wire_AlignmentResultSample, Result>(results, limits, [&](Result&& r) {
      // A result for another client reusing the job id (its rejection) ends nothing here.
      const auto waiting = jobs.find(r.job_id);
      if (waiting != jobs.end() && waiting->second.request.client != r.client) return;
      auto it = published.find(r.job_id);
      if (it != published.end() && it->second.client != r.client) return;
      // The job is over: late joiners need its hypotheses no more.
      remember_done(r.job_id);
      jobs.erase(r.job_id);
      if (it != published.end()) withdraw(it);
    });

    for (auto it = jobs.begin(); it != jobs.end() && !StopRequested();) {
      Job& job = it->second;
      const auto src = cache.Find(job.src), dst = cache.Find(job.dst);
      if (src == nullptr || dst == nullptr) {
        if (NowMs() > job.deadline_ms) {
          Log("job '" + it->first + "': gave up waiting for its arrangements");
          remember_done(it->first);
          it = jobs.erase(it);
        } else {
          ++it;
        }
        continue;
      }
      Batch head;
      head.job_id = job.request.job_id;
      head.round = 0;
      head.src_map_id = job.src.map_id;
      head.src_version = job.src.version;
      head.dst_map_id = job.dst.map_id;
      head.dst_version = job.dst.version;
      head.src_interpreter_config = job.src.interpreter_config;
      head.dst_interpreter_config = job.dst.interpreter_config;
      std::vector<Batch> batches;
      if (!src->error.empty() || !dst->error.empty()) {
        // The coordinator reports the interpretation error itself; an empty set lets it finish.
        head.error = "interpretation failed";
        batches.push_back(head);
      } else {
        const double start = NowMs();
        HypothesisSet set;
        const uint64_t pairs =
            uint64_t{src->arrangement.faces.size()} * dst->arrangement.faces.size();
        try {
          if (pairs > kMaxFacePairs) {
            throw Error(Error::Kind::kInput, std::to_string(src->arrangement.faces.size()) + " x " +
                                                 std::to_string(dst->arrangement.faces.size()) +
                                                 " faces exceed the limit of " +
                                                 std::to_string(kMaxFacePairs) + " face pairs");
          }
          set = Hypothesize(src->arrangement, dst->arrangement, job.options.hypothesizer());
        } catch (const std::exception& e) {
          head.error = std::string("hypothesizing failed: ") + e.what();
          head.error = head.error.substr(0, 1000);
        }
        head.generated = set.generated;
        head.hypothesize_ms = NowMs() - start;
        const size_t n = set.hypotheses.size();
        const size_t count =
            std::max<size_t>(1, (n + kHypothesesPerBatch - 1) / kHypothesesPerBatch);
        for (size_t b = 0; b < count; ++b) {
          Batch batch = head;
          batch.batch_index = static_cast<uint32_t>(b);
          batch.batch_count = static_cast<uint32_t>(count);
          const size_t lo = b * kHypothesesPerBatch, hi = std::min(n, lo + kHypothesesPerBatch);
          if (lo < hi) {
            batch.hypotheses.assign(set.hypotheses.begin() + lo, set.hypotheses.begin() + hi);
          }
          batches.push_back(std::move(batch));
        }
        Log("job '" + head.job_id + "': " + std::to_string(n) + " hypotheses kept of " +
            std::to_string(set.generated) + " generated, " +
            std::to_string(static_cast<int>(head.hypothesize_ms)) + " ms, " +
            std::to_string(count) + " batches");
      }
      if (!published.count(head.job_id)) {
        while (published.size() >= kPublishedJobs && !published_order.empty()) {
          const auto oldest = published.find(published_order.front());
          if (oldest != published.end()) withdraw(oldest);
          published_order.pop_front();
        }
        // Ids whose result came are erased from `published` only: compact now and then.
        if (published_order.size() > 2 * kPublishedJobs) {
          std::deque<std::string> live;
          for (const std::string& id : published_order) {
            if (published.count(id)) live.push_back(id);
          }
          published_order.swap(live);
        }
        published_order.push_back(head.job_id);
      }
      Published& sent = published[head.job_id];
      sent.client = job.request.client;
      auto& keys = sent.keys;
      for (Batch& b : batches) {
        b.slot = slots.Acquire(IdOf(b));
        BatchOut out(b);
        hypotheses.Write(out.sample());
        Batch key = b;
        key.hypotheses.clear();
        keys.push_back(std::move(key));
      }
      status.CountResults();
      remember_done(it->first);
      it = jobs.erase(it);
    }
    std::vector<std::pair<std::string, double>> waiting;
    for (const auto& [id, job] : jobs) waiting.emplace_back(id, job.start_ms);
    status.SetJobs(jobs.size(), std::move(waiting));
  }
  Log("stopping");
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode("mapalign-hypothesizer", argc, argv, mapalign::wire::Run,
                                 {"config", "domain"});
}
