#include "mapalign/job_table.h"

#include <algorithm>

#include "mapalign/wire/topics.h"

namespace mapalign::coordinator {

using wire::ArrangementIn;
using wire::ArrangementKey;
using wire::Batch;
using wire::kRefineRound;
using wire::Request;
using wire::Result;
using wire::ScorerInfo;
using wire::Scores;

JobTable::JobTable(JobTableHooks hooks, Journal* journal, uint64_t incarnation)
    : hooks_(std::move(hooks)), journal_(journal), incarnation_(incarnation) {
  if (journal_ == nullptr) {
    own_journal_ = std::make_unique<MemoryJournal>(kJobsRemembered);
    journal_ = own_journal_.get();
  }
}

void JobTable::Recover(double now_ms) {
  now_ms_ = now_ms;
  const std::vector<Result> results = journal_->LatestResults(kResultsKept);
  for (const Result& r : results) Show(r);
  const std::vector<JournaledJob> jobs = journal_->InFlight();
  for (const JournaledJob& j : jobs) {
    if (by_id_.count(j.request.job_id)) continue;
    AddJob(j.request, j.start_ms, j.deadline_ms);
  }
  Log("recovered from the journal: " + std::to_string(jobs.size()) + " jobs in flight, " +
      std::to_string(results.size()) + " results republished");
  // A resumed job past its deadline fails at the next Tick.
}

void JobTable::Log(const std::string& line) const {
  if (hooks_.log) hooks_.log(line);
}

void JobTable::Drop(const std::string& topic, const std::string& why) const {
  if (hooks_.drop) hooks_.drop(topic, why);
}

void JobTable::OnScorer(const ScorerInfo& si) {
  auto it = scorers_by_id_.find(si.scorer_id);
  if (it != scorers_by_id_.end()) {  // a periodic announcement
    it->second.info = si;
    it->second.alive = true;
    return;
  }
  scorers_by_id_[si.scorer_id] = Scorer{si, true, {}};
  Log("scorer " + si.scorer_id + " joined (host " + si.host + ", pid " + std::to_string(si.pid) +
      ", capacity " + std::to_string(si.capacity) + ")");
}

void JobTable::OnScorerLost(const std::string& id) {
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

Result JobTable::ResultFor(const Request& request) const {
  Result r;
  r.job_id = request.job_id;
  r.client = request.client;
  r.src_map_id = request.src_map_id;
  r.src_version = request.src_version;
  r.dst_map_id = request.dst_map_id;
  r.dst_version = request.dst_version;
  return r;
}

void JobTable::OnRequest(const Request& request, double now_ms) {
  now_ms_ = now_ms;
  const Request& r = request;
  if (const std::optional<std::string> owner = journal_->ClientOf(r.job_id)) {
    // A repeat (a restarted coordinator reads the requests again: TRANSIENT_LOCAL) is ignored;
    // another client's job with the same id is refused on that client's own result key, so
    // the first client's result stays what it is.
    if (*owner == r.client) return;
    Result rejected = ResultFor(r);
    rejected.status = "error";
    rejected.error_kind = Error::Kind::kUsage;
    rejected.error = ("job id '" + r.job_id + "' is already used by another client ('" + *owner +
                      "'): job ids must be unique")
                         .substr(0, 1000);
    Drop(wire::kRequestsTopic,
         "request '" + r.job_id + "' from '" + r.client + "': its id is another client's job");
    Show(rejected);
    return;
  }
  if (by_id_.count(r.job_id)) return;
  proto::AlignOptions options;
  std::string why;
  if (!wire::OptionsFromText(r.config, &options, &why)) {
    Drop(wire::kRequestsTopic, "request '" + r.job_id + "': " + why);
    Result result = ResultFor(r);
    result.status = "error";
    result.error_kind = Error::Kind::kConfig;
    result.error = why.substr(0, 1000);  // "request config: ..."
    return Publish(result);
  }
  journal_->AddJob({r, now_ms, now_ms + r.timeout_ms});
  AddJob(r, now_ms, now_ms + r.timeout_ms);
}

void JobTable::AddJob(const Request& r, double start_ms, double deadline_ms) {
  Job job;
  job.request = r;
  std::string why;
  if (!wire::OptionsFromText(r.config, &job.options, &why)) {
    // Journaled with options that parsed then (another version): its result says why.
    Result result = ResultFor(r);
    result.status = "error";
    result.error_kind = Error::Kind::kConfig;
    result.error = why.substr(0, 1000);  // "request config: ..."
    return Publish(result);
  }
  // An empty config means the defaults: the refinement work carries them spelled out.
  if (job.request.config.find_first_not_of(" \t\r\n") == std::string::npos) {
    job.request.config = wire::OptionsToText(job.options);
  }
  job.src_key = wire::ArrangementKeyOf(r, job.options, MapRole::kSource);
  job.dst_key = wire::ArrangementKeyOf(r, job.options, MapRole::kDestination);
  job.start_ms = start_ms;
  job.deadline_ms = deadline_ms;
  job.seq = next_seq_++;
  Log("job '" + r.job_id + "' from " + (r.client.empty() ? "?" : r.client) + ": " +
      job.src_key.ToString() + " -> " + job.dst_key.ToString());
  by_id_[r.job_id] = job.seq;
  Job& added = jobs_.emplace(job.seq, std::move(job)).first->second;
  for (auto e = early_.begin(); e != early_.end();) {
    if (e->second.job_id == added.request.job_id) {
      early_hypotheses_ -= e->second.hypotheses.size();
      Adopt(added, std::move(e->second));
      e = early_.erase(e);
    } else {
      ++e;
    }
  }
}

void JobTable::OnArrangement(std::shared_ptr<const ArrangementIn> arrangement) {
  // Jobs waiting for it take it now: with more maps in flight than the cache holds, it could
  // be evicted before their next Tick (and it is never sent again).
  for (auto& [seq, job] : jobs_) {
    if (!job.src && job.src_key == arrangement->key) job.src = arrangement;
    if (!job.dst && job.dst_key == arrangement->key) job.dst = arrangement;
  }
  cache_.Add(std::move(arrangement));
}

void JobTable::OnArrangementWithdrawn(const ArrangementKey& key) { cache_.Erase(key); }

void JobTable::OnHypotheses(Batch b, double now_ms) {
  now_ms_ = now_ms;
  if (b.round != 0) {
    return Drop(wire::kHypothesesTopic,
                "batch of job '" + b.job_id + "': round " + std::to_string(b.round) + " is not 0");
  }
  auto j = by_id_.find(b.job_id);
  if (j == by_id_.end()) {
    if (journal_->Finished(b.job_id)) return;  // over
    // The hypothesizer can be quicker than the request's way here: keep it for a while.
    early_hypotheses_ += b.hypotheses.size();
    early_.emplace_back(now_ms, std::move(b));
    while (!early_.empty() &&
           (early_hypotheses_ > kEarlyHypotheses || now_ms - early_.front().first > kEarlyMs)) {
      early_hypotheses_ -= early_.front().second.hypotheses.size();
      early_.pop_front();
    }
    return;
  }
  Adopt(jobs_.at(j->second), std::move(b));
}

void JobTable::Adopt(Job& job, Batch b) {
  if (job.round != 0 || job.plan) return;
  if (b.src_map_id != job.src_key.map_id || b.src_version != job.src_key.version ||
      b.dst_map_id != job.dst_key.map_id || b.dst_version != job.dst_key.version ||
      b.src_interpreter_config != job.src_key.interpreter_config ||
      b.dst_interpreter_config != job.dst_key.interpreter_config) {
    return Drop(wire::kHypothesesTopic, "batch of job '" + b.job_id + "' names other maps");
  }
  if (!job.generated_batches.empty() &&
      job.generated_batches.begin()->second.batch_count != b.batch_count) {
    return Drop(wire::kHypothesesTopic, "batch of job '" + b.job_id + "': batch_count changed");
  }
  if (b.batch_count > kMaxRound0Batches) {
    job.failed = "hypothesizer sent " + std::to_string(b.batch_count) + " batches (limit " +
                 std::to_string(kMaxRound0Batches) + ")";
    return;
  }
  job.generated_batches[b.batch_index] = std::move(b);
  size_t total = 0;
  for (const auto& [index, batch] : job.generated_batches) total += batch.hypotheses.size();
  if (total > kMaxHypotheses) {
    job.failed = "more than " + std::to_string(kMaxHypotheses) + " hypotheses generated";
    job.generated_batches.clear();
  }
}

void JobTable::OnScores(const Scores& sc) {
  auto j = by_id_.find(sc.job_id);
  if (j == by_id_.end()) return;  // a job already finished: a duplicate
  Job& job = jobs_.at(j->second);
  if (sc.round != job.round || sc.batch_index >= job.batches.size()) return;
  WorkBatch& b = job.batches[sc.batch_index];
  if (b.done) return;  // finished twice (reassigned): counts once
  if (!sc.error.empty()) {
    // Only the assignee's failure of this very assignment counts (a stale one is ignored).
    if (sc.scorer_id != b.scorer || sc.attempt != b.attempt || sc.incarnation != incarnation_) {
      return;
    }
    auto owner = scorers_by_id_.find(b.scorer);
    if (owner != scorers_by_id_.end()) {
      owner->second.outstanding.erase({sc.job_id, sc.round, sc.batch_index});
    }
    ++b.failures;
    b.failed_on.insert(sc.scorer_id);
    Log("job '" + sc.job_id + "' round " + std::to_string(sc.round) + " batch " +
        std::to_string(sc.batch_index) + " failed on " + sc.scorer_id + " (failure " +
        std::to_string(b.failures) + "): " + sc.error);
    if (b.failures >= kMaxBatchFailures) {
      job.failed = "round " + std::to_string(sc.round) + " batch " +
                   std::to_string(sc.batch_index) + " failed on " + std::to_string(b.failures) +
                   " scorers: " + sc.error;
      return;
    }
    b.scorer.clear();
    ++b.attempt;
    return;
  }
  const bool refine = sc.round == kRefineRound;
  const size_t n = refine ? sc.refined.size() : sc.scores.size();
  bool same = n == b.hypotheses.size();
  for (size_t i = 0; same && i < n; ++i) {
    same =
        (refine ? sc.refined[i].hypothesis_id : sc.scores[i].hypothesis_id) == b.hypotheses[i].id;
  }
  if (!same) {
    return Drop(wire::kScoresTopic, "scores of batch " + std::to_string(sc.batch_index) +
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
}

// Cuts a round into batches: enough of them that every live scorer gets several (sharing
// stays even at the end of a job, a joining scorer finds work), not so many that the
// per-batch overhead shows.
void JobTable::StartRound(Job& job, uint32_t round, const std::vector<uint32_t>& indices) {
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
bool JobTable::StartRefinement(Job& job, double now_ms) {
  job.select_start_ms = now_ms;
  job.walls = std::make_unique<RefinementContext>(job.src->arrangement, job.dst->arrangement,
                                                  job.options.refinement());
  const std::vector<MatchScore> candidates =
      RefinementCandidates(job.src->arrangement, job.dst->arrangement, job.hypotheses, job.scores,
                           *job.walls, job.options);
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

void JobTable::Tick(double now_ms) {
  now_ms_ = now_ms;
  while (!result_keys_.empty() && now_ms - result_keys_.front().at_ms > kResultsKeptMs) {
    out_.results_withdrawn.emplace_back(result_keys_.front().job_id, result_keys_.front().client);
    result_keys_.pop_front();
  }
  std::vector<uint64_t> finished;
  for (auto& [seq, job] : jobs_) {
    bool over = false;
    try {
      over = AdvanceJob(job, now_ms);
    } catch (const std::exception& e) {  // what other nodes sent made a stage throw
      over = Fail(job, "error", Error::Kind::kInternal, std::string("coordinator: ") + e.what());
    }
    if (over) finished.push_back(seq);
  }
  for (uint64_t seq : finished) Finish(seq);
  Dispatch();
}

// True when the job is over (its result published).
bool JobTable::AdvanceJob(Job& job, double now) {
  if (!job.failed.empty()) return Fail(job, "error", Error::Kind::kInput, job.failed);
  if (!job.src) job.src = cache_.Find(job.src_key);
  if (!job.dst) job.dst = cache_.Find(job.dst_key);
  for (const auto* a : {&job.src, &job.dst}) {
    if (*a && !(*a)->error.empty()) {
      return Fail(job, "error", Error::Kind::kInput,
                  "map " + (*a)->key.ToString() + ": " + (*a)->error);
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
      const size_t src_faces = job.src->arrangement.faces.size();
      const size_t dst_faces = job.dst->arrangement.faces.size();
      for (const Hypothesis& h : b.hypotheses) {
        if (!job.hypotheses.empty() && h.id <= job.hypotheses.back().id) {
          return Fail(job, "error", Error::Kind::kInternal,
                      "hypothesizer sent hypothesis ids out of order");
        }
        const bool from_profiles = h.src_face == -1 && h.dst_face == -1;
        if (!from_profiles && (static_cast<size_t>(h.src_face) >= src_faces ||
                               static_cast<size_t>(h.dst_face) >= dst_faces)) {
          return Fail(job, "error", Error::Kind::kInternal,
                      "hypothesizer sent hypothesis " + std::to_string(h.id) +
                          " with a face index beyond the arrangements");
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
        if (StartRefinement(job, now)) return false;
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

bool JobTable::Complete(Job& job, double now) {
  // Selection's time includes the refinement round, as in `align`.
  const double select_start = job.select_start_ms > 0 ? job.select_start_ms : now;
  Result r = ResultFor(job.request);
  try {
    if (job.walls == nullptr) {  // no refinement round (no hypotheses)
      job.walls = std::make_unique<RefinementContext>(job.src->arrangement, job.dst->arrangement,
                                                      job.options.refinement());
    }
    r.result = SelectRefined(job.src->arrangement, job.dst->arrangement, job.hypotheses, job.scores,
                             job.refined, *job.walls, job.options);
  } catch (const std::exception& e) {
    return Fail(job, "error", Error::Kind::kInternal, std::string("selection: ") + e.what());
  }
  AlignmentResult& a = r.result;
  a.hypotheses_generated = job.generated;
  a.times.interpret_src_ms = job.src->interpret_ms;
  a.times.interpret_dst_ms = job.dst->interpret_ms;
  a.times.hypothesize_ms = job.hypothesize_ms;
  a.times.score_ms = select_start - job.score_start_ms;
  a.times.select_ms = now - select_start;
  a.times.total_ms = now - job.start_ms;
  r.status = a.aligned ? "ok" : "no_alignment";
  r.scorers_used = static_cast<uint32_t>(job.scorers_used.size());
  Publish(r);
  Log("job '" + r.job_id + "' " + r.status + ": score " + std::to_string(a.score) +
      ", hypothesis " + std::to_string(a.hypothesis_id) + ", " +
      std::to_string(a.hypotheses_scored) + " scored by " + std::to_string(r.scorers_used) +
      " scorers, " + std::to_string(static_cast<int>(a.times.total_ms)) + " ms");
  return true;
}

bool JobTable::Fail(Job& job, const std::string& status, Error::Kind kind,
                    const std::string& error) {
  Result r = ResultFor(job.request);
  r.status = status;
  r.error_kind = kind;
  r.error = error.substr(0, 1000);
  r.scorers_used = static_cast<uint32_t>(job.scorers_used.size());
  Publish(r);
  Log("job '" + r.job_id + "' " + status + ": " + r.error);
  return true;
}

// A result is journaled before it goes out, and only once: a published result is final (a
// restarted coordinator republishes it and never computes another for its job).
void JobTable::Publish(const Result& r) {
  if (journal_->Finished(r.job_id)) {
    Log("job '" + r.job_id + "' already has its result: the " + r.status + " is not published");
    return;
  }
  journal_->AddResult(r);
  Show(r);
}

void JobTable::Show(const Result& r) {
  out_.results.push_back(r);
  result_keys_.push_back({r.job_id, r.client, now_ms_});
  if (result_keys_.size() > kResultsKept) {
    out_.results_withdrawn.emplace_back(result_keys_.front().job_id, result_keys_.front().client);
    result_keys_.pop_front();
  }
}

void JobTable::Finish(uint64_t seq) {
  auto it = jobs_.find(seq);
  Job& job = it->second;
  for (Batch& key : job.work_keys) out_.work_withdrawn.push_back(std::move(key));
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
void JobTable::Dispatch() {
  for (auto& [seq, job] : jobs_) {
    for (uint32_t index = 0; index < job.batches.size(); ++index) {
      WorkBatch& b = job.batches[index];
      if (b.done || !b.scorer.empty()) continue;
      // A scorer that failed on the batch gets it again only when no other can take it.
      Scorer* best = nullptr;
      long best_free = 0;
      bool best_failed = true;
      for (auto& [id, s] : scorers_by_id_) {
        const long free =
            static_cast<long>(s.info.capacity) - static_cast<long>(s.outstanding.size());
        const bool failed = b.failed_on.count(id) > 0;
        if (s.alive && free > 0 &&
            (best == nullptr || (best_failed && !failed) ||
             (failed == best_failed && free > best_free))) {
          best = &s;
          best_free = free;
          best_failed = failed;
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
      w.incarnation = incarnation_;
      w.src_map_id = job.src_key.map_id;
      w.src_version = job.src_key.version;
      w.dst_map_id = job.dst_key.map_id;
      w.dst_version = job.dst_key.version;
      w.src_interpreter_config = job.src_key.interpreter_config;
      w.dst_interpreter_config = job.dst_key.interpreter_config;
      w.hypotheses = b.hypotheses;
      if (job.round == kRefineRound) {
        w.start_scores = b.start_scores;
        w.options = wire::RefinementToText(job.options.refinement());
      }
      if (b.attempt > 0) {
        Log("job '" + w.job_id + "' round " + std::to_string(w.round) + " batch " +
            std::to_string(index) + " reassigned to " + w.scorer_id + " (attempt " +
            std::to_string(b.attempt) + ")");
      }
      if (b.attempt == 0) {
        Batch key = w;
        key.hypotheses.clear();
        key.start_scores.clear();
        key.options.clear();
        job.work_keys.push_back(std::move(key));
      }
      out_.work.push_back(std::move(w));
    }
  }
}

}  // namespace mapalign::coordinator
