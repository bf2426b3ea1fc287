// Everything the coordinator decides, without DDS: the alignment jobs and their rounds, the
// live scorers and what each holds, and the results. mapalign-coordinator only moves samples
// in (On*) and out (TakeOutbox); time is passed in, so tests drive it with a fake clock.
//
// DDS has no competing consumers, so the table assigns: each round of a job (the rounds of
// ScoringPlan, exactly as Align runs them, then round 3: the RefinementCandidates, one per
// batch) is cut into batches, and each batch goes to one live scorer, never more than that
// scorer's capacity at once. A lost scorer's unfinished batches go to others; every batch
// counts once (the first score batch with exactly its ids wins), so the scores and refined
// candidates SelectRefined sees are the same set whatever the number of scorers, their order
// or their failures, and the result is bit-identical to `mapalign align`.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mapalign/coordinator.h"
#include "mapalign/journal.h"
#include "mapalign/wire/messages.h"

namespace mapalign::coordinator {

// Where the table's log lines and rejected inputs go (either may be empty: ignored). The node
// passes wire::Log and wire::Drop, so its stderr is what it always was.
struct JobTableHooks {
  std::function<void(const std::string& line)> log;
  std::function<void(const std::string& topic, const std::string& why)> drop;
};

// What the node is to publish, in this order, since the last TakeOutbox.
struct Outbox {
  std::vector<wire::Result> results;  // write on mapalign/results
  // (job id, client) of the results to unregister.
  std::vector<std::pair<std::string, std::string>> results_withdrawn;
  std::vector<wire::Batch> work_withdrawn;  // keys (no hypotheses) to unregister from work
  std::vector<wire::Batch> work;            // write on mapalign/work; scorer_id = assignee
};

class JobTable {
 public:
  // Bounds: the arrangements kept (a job in flight holds its own), results late joiners can
  // still read (those shown in the last kResultsKeptMs, at most kResultsKept), finished job ids
  // remembered without a journal file (so a repeated request is ignored), round-0 batches kept
  // that came before their request (by the hypotheses they hold) and for how long. Results are
  // kept by age, not only by count: each costs its writer ~4 kB (Cyclone's serialized sample),
  // and a count filled at the pace of the jobs (a 16-robot fleet: 1024 results in 3 minutes,
  // the coordinator's memory growing all that time); a late joiner is late by seconds. A restarted
  // coordinator gets the round-0 batches of every job in flight at once, often before their
  // requests: 256 batches kept dropped the rest, and those jobs hung until their timeout.
  static constexpr size_t kArrangementCache = 256;
  static constexpr size_t kResultsKept = 1024;
  static constexpr double kResultsKeptMs = 60000;
  static constexpr size_t kJobsRemembered = 4096;
  static constexpr size_t kEarlyHypotheses = 1000000;
  static constexpr double kEarlyMs = 60000;
  // A hypothesis scores in microseconds: below this many per batch, messages would dominate.
  static constexpr size_t kMinScoringBatch = 128;
  // A job's generated set beyond this is refused (what the hypothesizer sends is network
  // input: a batch count of a million would otherwise be waited for and kept).
  static constexpr size_t kMaxHypotheses = 20000000;
  static constexpr uint32_t kMaxRound0Batches = 4096;
  // A work batch whose scorers failed on it (their stage code threw) this many times fails
  // its job with their reason instead of going on to the next scorer.
  static constexpr uint32_t kMaxBatchFailures = 2;

  // `journal` (not owned; null: an in-memory one) keeps the jobs and results; `incarnation`
  // marks the work batches this table writes (unique per coordinator process).
  explicit JobTable(JobTableHooks hooks = {}, Journal* journal = nullptr, uint64_t incarnation = 0);

  // After a restart: resumes the journal's jobs in flight (their deadlines as journaled: one
  // already past fails at the next Tick) and republishes the latest results.
  void Recover(double now_ms);

  // A scorer's announcement (first or periodic); a lost one that announces again is back.
  void OnScorer(const wire::ScorerInfo& info);
  // Liveliness lost or the scorer left: its unfinished batches go back to the pool.
  void OnScorerLost(const std::string& scorer_id);
  // A new job (repeats of a job in flight or finished are ignored; the same job id from
  // another client is rejected with an error result keyed by that client). A config that does
  // not parse gets an error result at once.
  void OnRequest(const wire::Request& request, double now_ms);
  void OnArrangement(std::shared_ptr<const wire::ArrangementIn> arrangement);
  // The interpreter withdrew it (a superseded map version): jobs holding it keep it.
  void OnArrangementWithdrawn(const wire::ArrangementKey& key);
  // A round-0 batch from the hypothesizer (kept a while when its request is not here yet).
  void OnHypotheses(wire::Batch batch, double now_ms);
  // A scorer's answer to a work batch; a second answer to the same batch is ignored. An
  // answer with an error (the scorer failed on the batch) sends it to another scorer, or
  // fails the job after kMaxBatchFailures.
  void OnScores(const wire::Scores& scores);
  // Advances every job (next round, result, timeout at its deadline), then gives the waiting
  // batches, oldest job first, to the live scorers with free capacity.
  void Tick(double now_ms);

  Outbox TakeOutbox() { return std::exchange(out_, Outbox{}); }
  size_t jobs_in_flight() const { return jobs_.size(); }
  // The jobs in flight, oldest first: id and start (the now_ms its request came at).
  std::vector<std::pair<std::string, double>> JobStarts() const {
    std::vector<std::pair<std::string, double>> starts;
    for (const auto& [seq, job] : jobs_) starts.emplace_back(job.request.job_id, job.start_ms);
    return starts;
  }

 private:
  struct WorkBatch {
    std::vector<Hypothesis> hypotheses;
    std::vector<double> start_scores;  // round 3: each candidate's match score
    std::string scorer;                // assignee; empty = waiting for a scorer
    uint32_t attempt = 0;
    bool done = false;
    uint32_t failures = 0;
    std::set<std::string> failed_on;  // scorers that failed on it: others are preferred
  };

  struct Job {
    uint64_t seq = 0;
    wire::Request request;
    proto::AlignOptions options;
    wire::ArrangementKey src_key, dst_key;
    std::shared_ptr<const wire::ArrangementIn> src, dst;
    double start_ms = 0, deadline_ms = 0;
    // Round 0: the generated set, from the hypothesizer.
    std::map<uint32_t, wire::Batch> generated_batches;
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
    // The wall grids of src and dst, made once when refinement starts: they pick the
    // candidates and rate the winner. Declared after src and dst, which it refers to.
    std::unique_ptr<RefinementContext> walls;
    double score_start_ms = 0, select_start_ms = 0;
    std::set<std::string> scorers_used;
    std::vector<wire::Batch> work_keys;  // to withdraw from mapalign/work when the job is over
    std::string failed;                  // non-empty: fail the job with this at the next Tick
  };

  struct Scorer {
    wire::ScorerInfo info;
    bool alive = true;
    std::set<std::tuple<std::string, uint32_t, uint32_t>> outstanding;  // job, round, index
  };

  void Log(const std::string& line) const;
  void Drop(const std::string& topic, const std::string& why) const;
  void Adopt(Job& job, wire::Batch b);
  void StartRound(Job& job, uint32_t round, const std::vector<uint32_t>& indices);
  bool StartRefinement(Job& job, double now_ms);
  bool AdvanceJob(Job& job, double now_ms);
  bool Complete(Job& job, double now_ms);
  bool Fail(Job& job, const std::string& status, Error::Kind kind, const std::string& error);
  void AddJob(const wire::Request& r, double start_ms, double deadline_ms);
  wire::Result ResultFor(const wire::Request& request) const;  // identity echoed
  void Publish(const wire::Result& r);
  // To the outbox, withdrawing the oldest beyond kResultsKept (and, at Tick, those shown more
  // than kResultsKeptMs ago).
  void Show(const wire::Result& r);
  void Finish(uint64_t seq);
  void Dispatch();

  JobTableHooks hooks_;
  std::unique_ptr<Journal> own_journal_;
  Journal* journal_;
  uint64_t incarnation_;
  Outbox out_;
  wire::ArrangementCache cache_{kArrangementCache};
  std::map<uint64_t, Job> jobs_;  // by arrival: older jobs are served first
  std::map<std::string, uint64_t> by_id_;
  uint64_t next_seq_ = 0;
  std::map<std::string, Scorer> scorers_by_id_;
  struct Shown {
    std::string job_id, client;
    double at_ms = 0;
  };
  std::deque<Shown> result_keys_;  // oldest first
  double now_ms_ = 0;              // the latest time passed in (when a result is shown)
  std::deque<std::pair<double, wire::Batch>> early_;  // round-0 batches of jobs not requested
  size_t early_hypotheses_ = 0;
};

}  // namespace mapalign::coordinator
