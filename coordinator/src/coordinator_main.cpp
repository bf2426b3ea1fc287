// mapalign-coordinator: tracks alignment jobs, shares their scoring and refinement among the
// live scorers and publishes each job's result (TRANSIENT_LOCAL).
//
// DDS has no competing consumers, so the coordinator assigns: each round of a job (the rounds
// of ScoringPlan, exactly as Align runs them, then round 3: the RefinementCandidates, one per
// batch) is cut into batches, and each batch is written on mapalign/work naming one live
// scorer, never more than that scorer's capacity at once. A scorer whose liveliness is lost
// (1 s lease) has its unfinished batches given to others; every batch counts once (the first
// score batch with exactly its ids wins), so the scores and refined candidates SelectRefined
// sees are the same set whatever the number of scorers, their order or their failures, and
// the result is bit-identical to `mapalign align`.
#include <algorithm>
#include <deque>
#include <map>
#include <memory>
#include <set>

#include "mapalign/coordinator.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"

namespace mapalign::wire {
namespace {

constexpr size_t kArrangementCache = 64;
constexpr size_t kResultsKept = 1024;  // results late joiners can still read
constexpr size_t kJobsRemembered = 4096;
constexpr size_t kEarlyKept = 256;
constexpr size_t kMinScoringBatch =
    128;  // hypotheses; see StartRound  // hypothesis batches that came before their request
constexpr double kEarlyMs = 60000;

struct WorkBatch {
  std::vector<Hypothesis> hypotheses;
  std::vector<double> start_scores;  // round 3: each candidate's match score
  std::string scorer;                // assignee; empty = waiting for a scorer
  uint32_t attempt = 0;
  bool done = false;
};

struct Job {
  uint64_t seq = 0;
  Request request;
  proto::AlignOptions options;
  ArrangementKey src_key, dst_key;
  std::shared_ptr<const ArrangementIn> src, dst;
  double start_ms = 0, deadline_ms = 0;
  // Round 0: the generated set, from the hypothesizer.
  std::map<uint32_t, Batch> generated_batches;
  std::vector<Hypothesis> hypotheses;
  uint64_t generated = 0;
  double hypothesize_ms = 0;
  std::unique_ptr<ScoringPlan> plan;
  // Rounds 1 and 2: scoring; round 3 (kRefineRound): refinement.
  uint32_t round = 0;
  std::vector<WorkBatch> batches;
  size_t batches_done = 0;
  std::vector<MatchScore> scores;         // rounds 1 and 2
  std::vector<RefinedCandidate> refined;  // round 3
  double score_start_ms = 0, select_start_ms = 0;
  std::set<std::string> scorers_used;
  std::vector<Batch> work_keys;  // to withdraw from mapalign/work when the job is over
};

struct Scorer {
  ScorerInfo info;
  bool alive = true;
  std::set<std::tuple<std::string, uint32_t, uint32_t>> outstanding;  // job, round, index
};

class Coordinator {
 public:
  explicit Coordinator(int domain)
      : participant_(domain),
        requests_topic_(participant_, &mapalign_wire_AlignmentRequest_desc, kRequestsTopic),
        arrangements_topic_(participant_, &mapalign_wire_ArrangementSample_desc,
                            kArrangementsTopic),
        hypotheses_topic_(participant_, &mapalign_wire_HypothesisBatch_desc, kHypothesesTopic),
        work_topic_(participant_, &mapalign_wire_HypothesisBatch_desc, kWorkTopic),
        scores_topic_(participant_, &mapalign_wire_ScoreBatch_desc, kScoresTopic),
        results_topic_(participant_, &mapalign_wire_AlignmentResultSample_desc, kResultsTopic),
        scorers_topic_(participant_, &mapalign_wire_ScorerStatus_desc, kScorersTopic),
        requests_(requests_topic_),
        arrangements_(arrangements_topic_),
        hypotheses_(hypotheses_topic_),
        scores_(scores_topic_),
        scorers_(scorers_topic_),
        work_(work_topic_),
        results_(results_topic_),
        waitset_(participant_) {
    for (const Reader* r : {&requests_, &arrangements_, &hypotheses_, &scores_, &scorers_}) {
      waitset_.Attach(*r);
    }
  }

  void Loop(int domain) {
    Log("ready on domain " + std::to_string(domain));
    while (!StopRequested()) {
      waitset_.Wait(50);
      TakeScorers();
      TakeRequests();
      TakeArrangements();
      TakeHypotheses();
      TakeScores();
      Advance();
      Dispatch();
    }
    Log("stopping with " + std::to_string(jobs_.size()) + " jobs in flight");
  }

 private:
  void TakeScorers() {
    scorers_.TakeEach<mapalign_wire_ScorerStatus>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data) {
            if (info.instance_state != DDS_IST_ALIVE && s.scorer_id != nullptr) Lost(s.scorer_id);
            return;
          }
          ScorerInfo si;
          std::string why;
          if (!FromWire(s, limits_, &si, &why)) return Drop(kScorersTopic, why);
          auto it = scorers_by_id_.find(si.scorer_id);
          if (it != scorers_by_id_.end()) {  // a periodic announcement
            it->second.info = si;
            it->second.alive = true;
            return;
          }
          scorers_by_id_[si.scorer_id] = Scorer{si, true, {}};
          Log("scorer " + si.scorer_id + " joined (host " + si.host + ", pid " +
              std::to_string(si.pid) + ", capacity " + std::to_string(si.capacity) + ")");
        });
  }

  // Liveliness lost or the scorer left: its unfinished batches go back to the pool.
  void Lost(const std::string& id) {
    auto it = scorers_by_id_.find(id);
    if (it == scorers_by_id_.end() || !it->second.alive) return;
    it->second.alive = false;
    size_t reassigned = 0;
    for (const auto& [job_id, round, index] : it->second.outstanding) {
      auto j = by_id_.find(job_id);
      if (j == by_id_.end()) continue;
      Job& job = jobs_.at(j->second);
      if (job.round != round || index >= job.batches.size()) continue;
      WorkBatch& b = job.batches[index];
      if (b.done || b.scorer != id) continue;
      b.scorer.clear();
      ++b.attempt;
      ++reassigned;
    }
    it->second.outstanding.clear();
    scorers_by_id_.erase(it);
    Log("scorer " + id + " lost: reassigning " + std::to_string(reassigned) + " batches");
  }

  void TakeRequests() {
    requests_.TakeEach<mapalign_wire_AlignmentRequest>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          Job job;
          std::string why;
          if (!FromWire(s, limits_, &job.request, &why)) return Drop(kRequestsTopic, why);
          const Request& r = job.request;
          if (done_.count(r.job_id) || by_id_.count(r.job_id)) return;
          if (!OptionsFromText(r.config, &job.options, &why)) {
            Drop(kRequestsTopic, "request '" + r.job_id + "': " + why);
            Result result;
            result.job_id = r.job_id;
            result.status = "error";
            result.error_kind = Error::Kind::kConfig;
            result.error = ("request config: " + why).substr(0, 1000);
            return Publish(result);
          }
          const uint64_t config = InterpreterConfigVersion(job.options.interpreter());
          job.src_key = {r.src_map_id, r.src_version, config};
          job.dst_key = {r.dst_map_id, r.dst_version, config};
          job.start_ms = NowMs();
          job.deadline_ms = job.start_ms + r.timeout_ms;
          job.seq = next_seq_++;
          Log("job '" + r.job_id + "' from " + (r.client.empty() ? "?" : r.client) + ": " +
              job.src_key.ToString() + " -> " + job.dst_key.ToString());
          by_id_[r.job_id] = job.seq;
          Job& added = jobs_.emplace(job.seq, std::move(job)).first->second;  // r is gone now
          for (auto e = early_.begin(); e != early_.end();) {
            if (e->second.job_id == added.request.job_id) {
              Adopt(added, std::move(e->second));
              e = early_.erase(e);
            } else {
              ++e;
            }
          }
        });
  }

  void TakeArrangements() {
    arrangements_.TakeEach<mapalign_wire_ArrangementSample>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          auto in = std::make_shared<ArrangementIn>();
          std::string why;
          if (!FromWire(s, limits_, in.get(), &why)) return Drop(kArrangementsTopic, why);
          cache_.Add(std::move(in));
        });
  }

  void TakeHypotheses() {
    hypotheses_.TakeEach<mapalign_wire_HypothesisBatch>(
        [&](const auto& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          Batch b;
          std::string why;
          if (!FromWire(s, limits_, &b, &why)) return Drop(kHypothesesTopic, why);
          if (b.round != 0)
            return Drop(kHypothesesTopic, "batch of job '" + b.job_id + "': round " +
                                              std::to_string(b.round) + " is not 0");
          if (done_.count(b.job_id)) return;  // over
          auto j = by_id_.find(b.job_id);
          if (j == by_id_.end()) {
            // The hypothesizer can be quicker than the request's way here: keep it for a while.
            early_.emplace_back(NowMs(), std::move(b));
            while (!early_.empty() &&
                   (early_.size() > kEarlyKept || NowMs() - early_.front().first > kEarlyMs)) {
              early_.pop_front();
            }
            return;
          }
          Adopt(jobs_.at(j->second), std::move(b));
        });
  }

  void Adopt(Job& job, Batch b) {
    if (job.round != 0 || job.plan) return;
    if (b.src_map_id != job.src_key.map_id || b.src_version != job.src_key.version ||
        b.dst_map_id != job.dst_key.map_id || b.dst_version != job.dst_key.version ||
        b.interpreter_config != job.src_key.interpreter_config) {
      return Drop(kHypothesesTopic, "batch of job '" + b.job_id + "' names other maps");
    }
    if (!job.generated_batches.empty() &&
        job.generated_batches.begin()->second.batch_count != b.batch_count) {
      return Drop(kHypothesesTopic, "batch of job '" + b.job_id + "': batch_count changed");
    }
    job.generated_batches[b.batch_index] = std::move(b);
  }

  void TakeScores() {
    scores_.TakeEach<mapalign_wire_ScoreBatch>([&](const auto& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Scores sc;
      std::string why;
      if (!FromWire(s, limits_, &sc, &why)) return Drop(kScoresTopic, why);
      auto j = by_id_.find(sc.job_id);
      if (j == by_id_.end()) return;  // a job already finished: a duplicate
      Job& job = jobs_.at(j->second);
      if (sc.round != job.round || sc.batch_index >= job.batches.size()) return;
      WorkBatch& b = job.batches[sc.batch_index];
      if (b.done) return;  // finished twice (reassigned): counts once
      const bool refine = sc.round == kRefineRound;
      const size_t n = refine ? sc.refined.size() : sc.scores.size();
      bool same = n == b.hypotheses.size();
      for (size_t i = 0; same && i < n; ++i) {
        same = (refine ? sc.refined[i].hypothesis_id : sc.scores[i].hypothesis_id) ==
               b.hypotheses[i].id;
      }
      if (!same) {
        return Drop(kScoresTopic, "scores of batch " + std::to_string(sc.batch_index) +
                                      " of job '" + sc.job_id + "' from " + sc.scorer_id +
                                      ": ids differ from the batch's");
      }
      b.done = true;
      ++job.batches_done;
      job.scores.insert(job.scores.end(), sc.scores.begin(), sc.scores.end());
      job.refined.insert(job.refined.end(), sc.refined.begin(), sc.refined.end());
      job.scorers_used.insert(sc.scorer_id);
      auto owner = scorers_by_id_.find(b.scorer);
      if (owner != scorers_by_id_.end()) {
        owner->second.outstanding.erase({sc.job_id, sc.round, sc.batch_index});
      }
    });
  }

  // Cuts a round into batches: enough of them that every live scorer gets several (sharing
  // stays even at the end of a job, a joining scorer finds work), not so many that the
  // per-batch overhead shows. A hypothesis scores in microseconds, so a scoring batch holds
  // at least kMinScoringBatch of them (messages, not scoring, would dominate below that).
  void StartRound(Job& job, uint32_t round, const std::vector<uint32_t>& indices) {
    job.round = round;
    job.batches.clear();
    job.batches_done = 0;
    size_t capacity = 0;
    for (const auto& [id, s] : scorers_by_id_) capacity += s.alive ? s.info.capacity : 0;
    const size_t target = std::max<size_t>(16, 4 * capacity);
    const size_t size =
        std::clamp<size_t>((indices.size() + target - 1) / target, kMinScoringBatch, 5000);
    for (size_t lo = 0; lo < indices.size(); lo += size) {
      WorkBatch b;
      for (size_t i = lo; i < std::min(indices.size(), lo + size); ++i) {
        b.hypotheses.push_back(job.hypotheses[indices[i]]);
      }
      job.batches.push_back(std::move(b));
    }
    Log("job '" + job.request.job_id + "' round " + std::to_string(round) + ": " +
        std::to_string(indices.size()) + " hypotheses in " + std::to_string(job.batches.size()) +
        " batches");
  }

  // Round 3: the candidates selection refines, one per batch (about 10 ms of ICP each, the
  // bulk of a job's work: one per batch lets every scorer take a share). False when there is
  // nothing to refine.
  bool StartRefinement(Job& job) {
    job.select_start_ms = NowMs();
    const std::vector<MatchScore> candidates = RefinementCandidates(
        job.src->arrangement, job.dst->arrangement, job.hypotheses, job.scores, job.options);
    if (candidates.empty()) return false;
    std::map<uint32_t, const Hypothesis*> by_id;
    for (const Hypothesis& h : job.hypotheses) by_id.emplace(h.id, &h);
    job.round = kRefineRound;
    job.batches.clear();
    job.batches_done = 0;
    for (const MatchScore& c : candidates) {
      WorkBatch b;
      b.hypotheses.push_back(*by_id.at(c.hypothesis_id));
      b.start_scores.push_back(c.score);
      job.batches.push_back(std::move(b));
    }
    Log("job '" + job.request.job_id + "' refinement: " + std::to_string(candidates.size()) +
        " candidates in " + std::to_string(job.batches.size()) + " batches");
    return true;
  }

  void Advance() {
    const double now = NowMs();
    std::vector<uint64_t> finished;
    for (auto& [seq, job] : jobs_) {
      if (AdvanceJob(job, now)) finished.push_back(seq);
    }
    for (uint64_t seq : finished) Finish(seq);
  }

  // True when the job is over (its result published).
  bool AdvanceJob(Job& job, double now) {
    if (!job.src) job.src = Cached(job.src_key);
    if (!job.dst) job.dst = Cached(job.dst_key);
    for (const auto* a : {&job.src, &job.dst}) {
      if (*a && !(*a)->error.empty()) {
        return Fail(job, "error", Error::Kind::kInput,
                    "map " + (*a)->key.ToString() + ": interpretation failed: " + (*a)->error);
      }
    }
    if (job.round == 0 && !job.plan && job.src && job.dst && !job.generated_batches.empty() &&
        job.generated_batches.size() == job.generated_batches.begin()->second.batch_count) {
      for (auto& [index, b] : job.generated_batches) {
        if (!b.error.empty()) {
          return Fail(job, "error", Error::Kind::kInternal, "hypothesizer: " + b.error);
        }
        job.generated = b.generated;
        job.hypothesize_ms = b.hypothesize_ms;
        for (const Hypothesis& h : b.hypotheses) {
          if (!job.hypotheses.empty() && h.id <= job.hypotheses.back().id) {
            return Fail(job, "error", Error::Kind::kInternal,
                        "hypothesizer sent hypothesis ids out of order");
          }
          job.hypotheses.push_back(h);
        }
      }
      job.generated_batches.clear();
      job.score_start_ms = now;
      job.plan = std::make_unique<ScoringPlan>(job.hypotheses, job.options.selection());
      if (job.hypotheses.empty()) return Complete(job, now);
      StartRound(job, 1, job.plan->first_round());
    }
    if (job.round > 0 && job.batches_done == job.batches.size()) {
      if (job.round == 1 && job.plan->clustered()) {
        const std::vector<uint32_t> second = job.plan->SecondRound(job.scores);
        if (!second.empty()) {
          StartRound(job, 2, second);
          return false;
        }
      }
      if (job.round != kRefineRound) {
        try {
          if (StartRefinement(job)) return false;
        } catch (const std::exception& e) {
          return Fail(job, "error", Error::Kind::kInternal, std::string("selection: ") + e.what());
        }
      }
      return Complete(job, now);
    }
    if (now > job.deadline_ms) {
      std::string what;
      if (!job.src || !job.dst) {
        what = "map " + (job.src ? job.dst_key : job.src_key).ToString() +
               " never arrived (no arrangement)";
      } else if (!job.plan) {
        what = "no hypotheses from a hypothesizer";
      } else {
        size_t live = 0;
        for (const auto& [id, s] : scorers_by_id_) live += s.alive;
        what = (job.round == kRefineRound ? std::string("refinement round")
                                          : "scoring round " + std::to_string(job.round)) +
               " incomplete: " + std::to_string(job.batches_done) + " of " +
               std::to_string(job.batches.size()) + " batches (" + std::to_string(live) +
               " live scorers)";
      }
      return Fail(job, "timeout", Error::Kind::kInternal,
                  "timed out after " + std::to_string(job.request.timeout_ms) + " ms: " + what);
    }
    return false;
  }

  bool Complete(Job& job, double now) {
    // Selection's time includes the refinement round, as in `align`.
    const double select_start = job.select_start_ms > 0 ? job.select_start_ms : NowMs();
    Result r;
    r.job_id = job.request.job_id;
    try {
      r.result = SelectRefined(job.src->arrangement, job.dst->arrangement, job.hypotheses,
                               job.scores, job.refined, job.options);
    } catch (const std::exception& e) {
      return Fail(job, "error", Error::Kind::kInternal, std::string("selection: ") + e.what());
    }
    AlignmentResult& a = r.result;
    a.hypotheses_generated = job.generated;
    a.times.interpret_src_ms = job.src->interpret_ms;
    a.times.interpret_dst_ms = job.dst->interpret_ms;
    a.times.hypothesize_ms = job.hypothesize_ms;
    a.times.score_ms = select_start - job.score_start_ms;
    a.times.select_ms = NowMs() - select_start;
    a.times.total_ms = NowMs() - job.start_ms;
    (void)now;
    r.status = a.aligned ? "ok" : "no_alignment";
    r.scorers_used = static_cast<uint32_t>(job.scorers_used.size());
    Publish(r);
    Log("job '" + r.job_id + "' " + r.status + ": score " + std::to_string(a.score) +
        ", hypothesis " + std::to_string(a.hypothesis_id) + ", " +
        std::to_string(a.hypotheses_scored) + " scored by " + std::to_string(r.scorers_used) +
        " scorers, " + std::to_string(static_cast<int>(a.times.total_ms)) + " ms");
    return true;
  }

  bool Fail(Job& job, const std::string& status, Error::Kind kind, const std::string& error) {
    Result r;
    r.job_id = job.request.job_id;
    r.status = status;
    r.error_kind = kind;
    r.error = error.substr(0, 1000);
    r.scorers_used = static_cast<uint32_t>(job.scorers_used.size());
    Publish(r);
    Log("job '" + r.job_id + "' " + status + ": " + r.error);
    return true;
  }

  void Publish(const Result& r) {
    ResultOut out(r);
    results_.Write(out.sample());
    done_.insert(r.job_id);
    done_order_.push_back(r.job_id);
    if (done_order_.size() > kJobsRemembered) {
      done_.erase(done_order_.front());
      done_order_.pop_front();
    }
    result_keys_.push_back(r.job_id);
    if (result_keys_.size() > kResultsKept) {
      Result old;
      old.job_id = result_keys_.front();
      old.status = "ok";
      ResultOut key(old);
      results_.Unregister(key.sample());
      result_keys_.pop_front();
    }
  }

  void Finish(uint64_t seq) {
    auto it = jobs_.find(seq);
    Job& job = it->second;
    for (const Batch& key : job.work_keys) {
      BatchOut out(key);
      work_.Unregister(out.sample());
    }
    for (auto& [id, s] : scorers_by_id_) {
      for (auto o = s.outstanding.begin(); o != s.outstanding.end();) {
        o = std::get<0>(*o) == job.request.job_id ? s.outstanding.erase(o) : std::next(o);
      }
    }
    by_id_.erase(job.request.job_id);
    jobs_.erase(it);
  }

  // Gives every waiting batch, oldest job first, to the live scorer with the most free
  // capacity (ties: lowest id), never beyond its capacity.
  void Dispatch() {
    for (auto& [seq, job] : jobs_) {
      for (uint32_t index = 0; index < job.batches.size(); ++index) {
        WorkBatch& b = job.batches[index];
        if (b.done || !b.scorer.empty()) continue;
        Scorer* best = nullptr;
        long best_free = 0;
        for (auto& [id, s] : scorers_by_id_) {
          const long free =
              static_cast<long>(s.info.capacity) - static_cast<long>(s.outstanding.size());
          if (s.alive && free > best_free) {
            best = &s;
            best_free = free;
          }
        }
        if (best == nullptr) return;  // everyone is busy
        b.scorer = best->info.scorer_id;
        best->outstanding.insert({job.request.job_id, job.round, index});
        Batch w;
        w.job_id = job.request.job_id;
        w.round = job.round;
        w.batch_index = index;
        w.batch_count = static_cast<uint32_t>(job.batches.size());
        w.scorer_id = b.scorer;
        w.attempt = b.attempt;
        w.src_map_id = job.src_key.map_id;
        w.src_version = job.src_key.version;
        w.dst_map_id = job.dst_key.map_id;
        w.dst_version = job.dst_key.version;
        w.interpreter_config = job.src_key.interpreter_config;
        w.hypotheses = b.hypotheses;
        if (job.round == kRefineRound) {
          w.start_scores = b.start_scores;
          w.options = job.request.config;
        }
        BatchOut out(w);
        work_.Write(out.sample());
        if (b.attempt > 0) {
          Log("job '" + w.job_id + "' round " + std::to_string(w.round) + " batch " +
              std::to_string(index) + " reassigned to " + w.scorer_id + " (attempt " +
              std::to_string(b.attempt) + ")");
        }
        if (b.attempt == 0) {
          w.hypotheses.clear();
          w.start_scores.clear();
          w.options.clear();
          job.work_keys.push_back(std::move(w));
        }
      }
    }
  }

  std::shared_ptr<const ArrangementIn> Cached(const ArrangementKey& key) const {
    return cache_.Find(key);
  }

  Limits limits_;
  Participant participant_;
  Topic requests_topic_, arrangements_topic_, hypotheses_topic_, work_topic_, scores_topic_,
      results_topic_, scorers_topic_;
  Reader requests_, arrangements_, hypotheses_, scores_, scorers_;
  Writer work_, results_;
  WaitSet waitset_;

  ArrangementCache cache_{kArrangementCache};
  std::map<uint64_t, Job> jobs_;  // by arrival: older jobs are served first
  std::map<std::string, uint64_t> by_id_;
  uint64_t next_seq_ = 0;
  std::map<std::string, Scorer> scorers_by_id_;
  std::set<std::string> done_;
  std::deque<std::string> done_order_;
  std::deque<std::string> result_keys_;
  std::deque<std::pair<double, Batch>> early_;  // round-0 batches of jobs not yet requested
};

int Run(const Args& args) {
  const int domain = args.GetInt("domain", 0);
  (void)NodeOptions(args);  // validates --config; each job brings its own options
  Coordinator coordinator(domain);
  coordinator.Loop(domain);
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode("mapalign-coordinator", argc, argv, mapalign::wire::Run,
                                 {"config", "domain"});
}
