// mapalign-scorer: scores the hypothesis batches the coordinator assigns to it (rounds 1, 2)
// and refines the candidates it is given (round 3). Run any number, on any host. It announces
// itself on mapalign/scorers (AUTOMATIC liveliness, 1 s lease: a killed scorer is noticed in
// about a second and its batches go to others) and takes from mapalign/work only the batches
// naming it.
#include <unistd.h>

#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <thread>
#include <tuple>

#include "mapalign/scorer.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/status.h"

namespace mapalign::wire {
namespace {

// Scorers touch an arrangement only when a batch needs it, so a fleet's reference can wait
// behind many robot versions that needed no scoring (maps with no faces) before its first use:
// the cache holds enough of them (an office arrangement is ~0.1-0.3 MB).
constexpr size_t kArrangementCache = 256;
// Pairs whose scoring/refinement contexts are kept: jobs submitted together interleave their
// batches, and rebuilding a context per batch cost the scorers measurable CPU.
constexpr size_t kContextCache = 64;
constexpr size_t kRefinersPerPair = 4;  // refinement options seen per pair (one per config)

// A work batch as a slot of the work topic holds it: which batch, from which coordinator.
struct HeldBatch {
  BatchId id;
  uint64_t incarnation = 0;
  bool operator==(const HeldBatch& o) const { return id == o.id && incarnation == o.incarnation; }
};

// A ScoringContext and the arrangements it was built from (kept alive beside it), and the
// RefinementContexts made for it, by the text of the job options they came from.
struct PairContext {
  std::shared_ptr<const ArrangementIn> src, dst;
  std::unique_ptr<ScoringContext> context;
  std::map<std::string, std::unique_ptr<RefinementContext>> refiners;
};

// The refinement context for a round-3 batch; null (with why) when its options are bad.
const RefinementContext* RefinerFor(PairContext& pc, const std::string& options_text,
                                    std::string* why) {
  auto it = pc.refiners.find(options_text);
  if (it != pc.refiners.end()) return it->second.get();
  proto::RefinementOptions options;
  if (!RefinementFromText(options_text, &options, why)) return nullptr;
  if (pc.refiners.size() >= kRefinersPerPair) pc.refiners.clear();
  auto made =
      std::make_unique<RefinementContext>(pc.src->arrangement, pc.dst->arrangement, options);
  return pc.refiners.emplace(options_text, std::move(made)).first->second.get();
}

int Run(const Args& args) {
  ReleaseFreedMemoryBeyond(kFreedMemoryKept);
  const proto::AlignOptions node_options = NodeOptions(args);
  const int domain = args.GetInt("domain", 0);
  Limits limits;
  limits.max_pixels = node_options.interpreter().max_pixels();
  ScorerInfo me;
  me.host = HostName();
  me.pid = static_cast<int32_t>(getpid());
  me.scorer_id = args.Get("id", me.host + ":" + std::to_string(me.pid));
  const int capacity = args.GetInt("capacity", 2);
  if (capacity < 1 || static_cast<uint32_t>(capacity) > limits.max_capacity) {
    throw Error(Error::Kind::kUsage,
                "--capacity must be 1.." + std::to_string(limits.max_capacity));
  }
  me.capacity = static_cast<uint32_t>(capacity);
  me.threads = node_options.scorer().threads();
  const int threads_arg = args.GetInt("threads", -1);
  if (threads_arg != -1) {
    if (threads_arg < 0 || threads_arg > 256)
      throw Error(Error::Kind::kUsage, "--threads must be 0..256");
    me.threads = static_cast<uint32_t>(threads_arg);
  }
  // Refinement batches (one candidate each) run this many at once.
  const size_t refine_parallel =
      me.threads > 0 ? me.threads : std::max(1u, std::thread::hardware_concurrency());
  // Testing and benchmarking knob: wait this long before each batch, as a slow host would.
  const int delay_ms = args.GetInt("delay-ms", 0);
  SetProcessName("mapalign-scorer " + me.scorer_id);

  Node node(domain);
  Reader& arrangements = node.Subscribe(kArrangementsTopic);
  Reader& work = node.Subscribe(kWorkTopic);
  Writer& scores = node.Publish(kScoresTopic);
  Writer& status = node.Publish(kScorersTopic);
  StatusPublisher health(node.participant(), "scorer", node_options, me.scorer_id);
  health.SetCapacity(me.capacity);

  ArrangementCache cache(kArrangementCache);
  std::deque<std::pair<ArrangementKey, ArrangementKey>> context_order;
  std::map<std::pair<ArrangementKey, ArrangementKey>, PairContext> contexts;
  std::deque<Batch> queue;
  // The attempts taken of each batch, by batch and the coordinator's incarnation: a restarted
  // coordinator counts attempts from 0 again, and its batches must not pass for ones seen
  // before (they were skipped: jobs hung). Keyed as a withdrawal names a batch (HeldBatch), so
  // that forgetting one is a lookup, not a scan of every batch held.
  std::map<std::pair<BatchId, uint64_t>, std::set<uint32_t>> seen;

  // What each slot of the work topic holds (the withdrawal of a batch names only its slot).
  std::map<uint32_t, HeldBatch> slots;
  auto forget = [&](const HeldBatch& h) {
    auto same = [&](const std::string& job, uint32_t round, uint32_t index, uint64_t inc) {
      return BatchId{job, round, index} == h.id && inc == h.incarnation;
    };
    for (auto it = queue.begin(); it != queue.end();) {
      it = same(it->job_id, it->round, it->batch_index, it->incarnation) ? queue.erase(it) : it + 1;
    }
    seen.erase({h.id, h.incarnation});
  };

  std::map<std::string, double> job_seen;  // jobs with batches held: when the first came
  auto update_health = [&] {
    std::set<std::string> held;
    for (const Batch& b : queue) held.insert(b.job_id);
    for (auto j = job_seen.begin(); j != job_seen.end();) {
      j = held.count(j->first) ? std::next(j) : job_seen.erase(j);
    }
    health.SetLoad(static_cast<uint32_t>(queue.size()));
    health.SetJobs(job_seen.size(), {job_seen.begin(), job_seen.end()});
  };

  ScorerOut announce(me);
  status.Write(announce.sample());
  Log("ready on domain " + std::to_string(domain) + ", capacity " + std::to_string(me.capacity) +
      ", threads " + std::to_string(me.threads));

  double announced_ms = NowMs();
  while (!StopRequested()) {
    if (queue.empty()) node.Wait(200);
    // Now and then again: a coordinator that once took this scorer for lost (a lease missed
    // under load) sees it come back; the sample replaces the last one (KEEP_LAST 1).
    if (NowMs() - announced_ms > 2000) {
      status.Write(announce.sample());
      announced_ms = NowMs();
    }
    TakeArrangements(
        arrangements, limits,
        [&](ArrangementIn&& in) {
          cache.Add(std::make_shared<const ArrangementIn>(std::move(in)));
        },
        [&](const ArrangementKey& key) { cache.Erase(key); });
    work.TakeEach<mapalign_wire_HypothesisBatch>([&](const auto& s, const dds_sample_info_t& info) {
      if (!info.valid_data) {
        // The coordinator withdrew the batch in this slot (job over, or it is gone).
        if (info.instance_state != DDS_IST_ALIVE) {
          auto held = slots.find(s.slot);
          if (held != slots.end()) {
            forget(held->second);
            slots.erase(held);
          }
        }
        return;
      }
      Guarded(kWorkTopic, [&] {
        Batch b;
        std::string why;
        if (!FromWire(s, limits, &b, &why)) return Drop(kWorkTopic, why);
        if (b.round == 0)
          return Drop(kWorkTopic, "batch " + std::to_string(b.batch_index) + " of job '" +
                                      b.job_id + "': round 0 is not work");
        // A slot is reused only after its batch was withdrawn (or its coordinator replaced), so
        // another batch in it withdraws the one held; the withdrawal itself may never be seen
        // as a sample of its own when both arrive between two takes.
        const HeldBatch now{BatchId{b.job_id, b.round, b.batch_index}, b.incarnation};
        auto held = slots.find(b.slot);
        if (held == slots.end()) {
          slots.emplace(b.slot, now);
        } else if (!(held->second == now)) {
          forget(held->second);
          held->second = now;
        }
        if (b.scorer_id != me.scorer_id) return;
        if (!seen[{IdOf(b), b.incarnation}].insert(b.attempt).second) return;
        job_seen.emplace(b.job_id, NowMs());
        queue.push_back(std::move(b));
      });
    });
    update_health();
    if (queue.empty()) continue;

    // Work on the first batch whose arrangements are here: a scoring batch alone (ScoreAll
    // spreads it over the threads), or up to `refine_parallel` refinement batches of the same
    // pair at once (a candidate's ICP runs on one thread).
    bool worked = false;
    // A batch this scorer cannot do (its stage code threw): the coordinator is told why, and
    // gives it to another scorer or fails the job; the scorer goes on with the next one.
    auto fail = [&](const Batch& batch, const std::string& why) {
      Scores out;
      out.job_id = batch.job_id;
      out.round = batch.round;
      out.batch_index = batch.batch_index;
      out.scorer_id = me.scorer_id;
      out.attempt = batch.attempt;
      out.incarnation = batch.incarnation;
      out.error = why.substr(0, 1000);
      ScoresOut sample(out);
      scores.Write(sample.sample());
      Log("job '" + out.job_id + "' round " + std::to_string(out.round) + " batch " +
          std::to_string(out.batch_index) + " failed: " + out.error);
    };
    for (auto it = queue.begin(); it != queue.end(); ++it) {
      const ArrangementKey src{it->src_map_id, it->src_version, it->src_interpreter_config};
      const ArrangementKey dst{it->dst_map_id, it->dst_version, it->dst_interpreter_config};
      const auto a = cache.Find(src), b = cache.Find(dst);
      if (a == nullptr || b == nullptr) continue;
      const auto pair = std::make_pair(src, dst);
      auto ctx = contexts.find(pair);
      if (ctx == contexts.end()) {
        PairContext pc{a, b, nullptr, {}};
        try {
          pc.context = std::make_unique<ScoringContext>(pc.src->arrangement, pc.dst->arrangement);
        } catch (const std::exception& e) {
          worked = true;
          fail(*it, std::string("scoring context: ") + e.what());
          queue.erase(it);
          break;
        }
        ctx = contexts.emplace(pair, std::move(pc)).first;
        context_order.push_back(pair);
        if (context_order.size() > kContextCache) {
          contexts.erase(context_order.front());
          context_order.pop_front();
          ctx = contexts.find(pair);
        }
      }
      PairContext& pc = ctx->second;
      worked = true;
      if (it->round != kRefineRound) {
        if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        const double start = NowMs();
        Scores out;
        out.job_id = it->job_id;
        out.round = it->round;
        out.batch_index = it->batch_index;
        out.scorer_id = me.scorer_id;
        out.attempt = it->attempt;
        out.incarnation = it->incarnation;
        try {
          out.scores = ScoreAll(*pc.context, it->hypotheses, me.threads);
        } catch (const std::exception& e) {
          fail(*it, std::string("scoring: ") + e.what());
          queue.erase(it);
          break;
        }
        ScoresOut sample(out);
        scores.Write(sample.sample());
        health.CountResults();
        Log("job '" + out.job_id + "' round " + std::to_string(out.round) + " batch " +
            std::to_string(out.batch_index) + ": " + std::to_string(out.scores.size()) +
            " scored in " + std::to_string(static_cast<int>(NowMs() - start)) + " ms");
        queue.erase(it);
        break;
      }

      // Refinement: this batch and the next ones of the same pair and options.
      std::string why;
      const RefinementContext* refiner = nullptr;
      try {
        refiner = RefinerFor(pc, it->options, &why);
      } catch (const std::exception& e) {
        why = std::string("refinement context: ") + e.what();
      }
      if (refiner == nullptr) {
        Drop(kWorkTopic, "refinement batch " + std::to_string(it->batch_index) + " of job '" +
                             it->job_id + "': " + why);
        fail(*it, why);
        queue.erase(it);
        break;
      }
      std::vector<const Batch*> group{&*it};
      for (auto jt = std::next(it); jt != queue.end() && group.size() < refine_parallel; ++jt) {
        if (jt->round == kRefineRound && jt->src_map_id == it->src_map_id &&
            jt->src_version == it->src_version && jt->dst_map_id == it->dst_map_id &&
            jt->dst_version == it->dst_version &&
            jt->src_interpreter_config == it->src_interpreter_config &&
            jt->dst_interpreter_config == it->dst_interpreter_config &&
            jt->options == it->options) {
          group.push_back(&*jt);
        }
      }
      if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      const double start = NowMs();
      std::vector<Scores> outs(group.size());
      auto refine = [&](size_t g) {
        const Batch& batch = *group[g];
        Scores& out = outs[g];
        out.job_id = batch.job_id;
        out.round = batch.round;
        out.batch_index = batch.batch_index;
        out.scorer_id = me.scorer_id;
        out.attempt = batch.attempt;
        out.incarnation = batch.incarnation;
        // On a pool thread: an exception escaping it would end the process. It is carried
        // back in the answer instead.
        try {
          for (size_t i = 0; i < batch.hypotheses.size(); ++i) {
            out.refined.push_back(refiner->Refine(*pc.context, batch.hypotheses[i].id,
                                                  batch.hypotheses[i].transform,
                                                  batch.start_scores[i]));
          }
        } catch (const std::exception& e) {
          out.refined.clear();
          out.error = std::string("refinement: ") + e.what();
        }
      };
      std::vector<std::thread> pool;
      for (size_t g = 1; g < group.size(); ++g) pool.emplace_back(refine, g);
      refine(0);
      for (std::thread& t : pool) t.join();
      const int ms = static_cast<int>(NowMs() - start);
      std::set<BatchId> finished;
      for (const Scores& out : outs) {
        ScoresOut sample(out);
        scores.Write(sample.sample());
        if (!out.error.empty()) {
          Log("job '" + out.job_id + "' refinement batch " + std::to_string(out.batch_index) +
              " failed: " + out.error);
          finished.insert({out.job_id, out.round, out.batch_index});
          continue;
        }
        health.CountResults();
        Log("job '" + out.job_id + "' refinement batch " + std::to_string(out.batch_index) + ": " +
            std::to_string(out.refined.size()) + " refined in " + std::to_string(ms) + " ms (" +
            std::to_string(group.size()) + " at once)");
        finished.insert({out.job_id, out.round, out.batch_index});
      }
      group.clear();  // points into the queue
      for (auto q = queue.begin(); q != queue.end();) {
        q = finished.count({q->job_id, q->round, q->batch_index}) ? queue.erase(q) : q + 1;
      }
      break;
    }
    // Nothing scorable (arrangements not here yet): wait for data instead of spinning.
    if (!worked) node.Wait(20);
  }
  Log("stopping");
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode("mapalign-scorer", argc, argv, mapalign::wire::Run,
                                 {"config", "domain", "id", "capacity", "delay-ms", "threads"});
}
