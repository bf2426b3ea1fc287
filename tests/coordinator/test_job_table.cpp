// coordinator::JobTable without processes: the other nodes are played in-process (the
// hypothesizer's round-0 batches from Hypothesize, a scorer answering work batches with
// ScoreAll and RefinementContext::Refine) and time is a number the test advances. The result
// must be what AlignArrangements gives on the same arrangements, bit for bit, whatever the
// scorers, their failures or the order the inputs come in.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "arrangement_builders.h"
#include "mapalign/coordinator.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/job_table.h"
#include "mapalign/scorer.h"

namespace mapalign::coordinator {
namespace {

using wire::ArrangementIn;
using wire::ArrangementKey;
using wire::Batch;
using wire::Request;
using wire::Result;
using wire::ScorerInfo;
using wire::Scores;

// Two offices related by a known similarity, options that take every round (clustered:
// rounds 1 and 2, then refinement, round 3), what `align` gives on them, and a scorer's
// contexts. Built once: scoring contexts keep references to the arrangements.
struct World {
  proto::AlignOptions options;
  std::string config;
  Arrangement src, dst;
  ArrangementKey src_key, dst_key;
  HypothesisSet set;
  AlignmentResult expected;
  std::unique_ptr<ScoringContext> scoring;
  std::unique_ptr<RefinementContext> refiner;

  static const World& Get() {
    static const World world;
    return world;
  }

 private:
  World() {
    options = DefaultOptions();
    options.mutable_selection()->set_cluster_threshold(100);
    options.mutable_scorer()->set_threads(1);
    config = wire::OptionsToText(options);
    src = testing::OfficeArrangement(40);
    dst = testing::TransformArrangement(src, FromSimilarity({1.25, 8, 40, 25}), 1000, 800);
    const uint64_t interpreter = wire::InterpreterConfigVersion(options.interpreter());
    src_key = {"office", 11, interpreter};
    dst_key = {"office-warped", 22, interpreter};
    set = Hypothesize(src, dst, options.hypothesizer());
    expected = AlignArrangements(src, dst, options);
    scoring = std::make_unique<ScoringContext>(src, dst);
    refiner = std::make_unique<RefinementContext>(src, dst, options.refinement());
  }
};

Request MakeRequest(const std::string& job_id, uint32_t timeout_ms = 60000) {
  const World& w = World::Get();
  Request r;
  r.job_id = job_id;
  r.src_map_id = w.src_key.map_id;
  r.src_version = w.src_key.version;
  r.dst_map_id = w.dst_key.map_id;
  r.dst_version = w.dst_key.version;
  r.config = w.config;
  r.timeout_ms = timeout_ms;
  r.client = "test";
  return r;
}

std::shared_ptr<const ArrangementIn> In(const ArrangementKey& key, const Arrangement& a) {
  auto in = std::make_shared<ArrangementIn>();
  in->key = key;
  in->arrangement = a;
  in->interpret_ms = 1;
  return in;
}

// What the hypothesizer publishes for a job: the set cut into `count` round-0 batches.
std::vector<Batch> Round0(const std::string& job_id, size_t count) {
  const World& w = World::Get();
  const std::vector<Hypothesis>& hs = w.set.hypotheses;
  std::vector<Batch> out;
  const size_t per = (hs.size() + count - 1) / count;
  for (size_t b = 0; b < count; ++b) {
    Batch batch;
    batch.job_id = job_id;
    batch.batch_index = static_cast<uint32_t>(b);
    batch.batch_count = static_cast<uint32_t>(count);
    batch.src_map_id = w.src_key.map_id;
    batch.src_version = w.src_key.version;
    batch.dst_map_id = w.dst_key.map_id;
    batch.dst_version = w.dst_key.version;
    batch.src_interpreter_config = w.src_key.interpreter_config;
    batch.dst_interpreter_config = w.dst_key.interpreter_config;
    batch.generated = w.set.generated;
    batch.hypothesize_ms = 2;
    const size_t lo = std::min(hs.size(), b * per), hi = std::min(hs.size(), lo + per);
    batch.hypotheses.assign(hs.begin() + lo, hs.begin() + hi);
    out.push_back(std::move(batch));
  }
  return out;
}

// A scorer's answer to a work batch, as mapalign-scorer computes it.
Scores Answer(const Batch& work) {
  const World& w = World::Get();
  Scores s;
  s.job_id = work.job_id;
  s.round = work.round;
  s.batch_index = work.batch_index;
  s.scorer_id = work.scorer_id;
  s.attempt = work.attempt;
  if (work.round == wire::kRefineRound) {
    for (size_t i = 0; i < work.hypotheses.size(); ++i) {
      s.refined.push_back(w.refiner->Refine(*w.scoring, work.hypotheses[i].id,
                                            work.hypotheses[i].transform, work.start_scores[i]));
    }
  } else {
    s.scores = ScoreAll(*w.scoring, work.hypotheses, 1);
  }
  return s;
}

ScorerInfo MakeScorer(const std::string& id, uint32_t capacity) {
  ScorerInfo s;
  s.scorer_id = id;
  s.host = "test";
  s.pid = 1;
  s.capacity = capacity;
  return s;
}

void ExpectSameAsAlign(const Result& got) {
  const AlignmentResult& want = World::Get().expected;
  ASSERT_EQ(got.status, want.aligned ? "ok" : "no_alignment") << got.error;
  const AlignmentResult& a = got.result;
  EXPECT_EQ(a.aligned, want.aligned);
  EXPECT_EQ(a.reason, want.reason);
  EXPECT_EQ(a.transform.m, want.transform.m);  // bit-identical, not near
  EXPECT_EQ(a.score, want.score);
  EXPECT_EQ(a.hypothesis_id, want.hypothesis_id);
  EXPECT_EQ(a.hypotheses_generated, want.hypotheses_generated);
  EXPECT_EQ(a.hypotheses_kept, want.hypotheses_kept);
  EXPECT_EQ(a.hypotheses_scored, want.hypotheses_scored);
  EXPECT_EQ(a.src_faces, want.src_faces);
  EXPECT_EQ(a.dst_faces, want.dst_faces);
}

// A JobTable with its log captured, a fake clock, and the scorers' side: what each scorer
// holds (checked against its capacity after every tick) and the answers it owes.
struct Harness {
  explicit Harness(Journal* journal = nullptr, uint64_t incarnation = 0)
      : table({[this](const std::string& line) { log.push_back(line); },
               [this](const std::string& topic, const std::string& why) {
                 drops.push_back(topic + ": " + why);
               }},
              journal, incarnation) {}
  std::vector<std::string> log;
  std::vector<std::string> drops;
  JobTable table;
  double now = 1000;
  std::map<std::string, uint32_t> capacity;  // live scorers
  std::map<std::string, std::vector<Batch>> held;
  std::vector<Result> results;
  std::set<uint32_t> rounds;
  std::set<uint64_t> incarnations;  // of the work written
  size_t written = 0, withdrawn = 0;

  void Join(const std::string& id, uint32_t cap) {
    capacity[id] = cap;
    table.OnScorer(MakeScorer(id, cap));
  }
  // The scorer dies: what it held is never answered.
  void Kill(const std::string& id) {
    capacity.erase(id);
    held.erase(id);
    table.OnScorerLost(id);
  }
  bool Holds(const std::string& id) const {
    auto it = held.find(id);
    return it != held.end() && !it->second.empty();
  }
  void Tick() {
    table.Tick(now);
    Outbox out = table.TakeOutbox();
    for (Result& r : out.results) results.push_back(std::move(r));
    withdrawn += out.work_withdrawn.size();
    for (const Batch& key : out.work_withdrawn) EXPECT_TRUE(key.hypotheses.empty());
    for (Batch& w : out.work) {
      ++written;
      incarnations.insert(w.incarnation);
      rounds.insert(w.round);
      ASSERT_EQ(capacity.count(w.scorer_id), 1u) << "assigned to a scorer not alive";
      held[w.scorer_id].push_back(std::move(w));
    }
    for (const auto& [id, batches] : held) {
      EXPECT_LE(batches.size(), capacity[id]) << id << " beyond its capacity";
    }
  }
  // Every live scorer answers everything it holds (in reverse if asked, each answer twice if
  // asked), then time passes.
  void AnswerAll(bool reverse = false, bool twice = false) {
    std::vector<Batch> all;
    for (auto& [id, batches] : held) {
      for (Batch& b : batches) all.push_back(std::move(b));
      batches.clear();
    }
    if (reverse) std::reverse(all.begin(), all.end());
    for (const Batch& b : all) {
      const Scores s = Answer(b);
      table.OnScores(s);
      if (twice) table.OnScores(s);
    }
    now += 10;
  }
  // Ticks and answers until a result comes (or gives up: a test failure).
  const Result& RunToResult(bool reverse = false, bool twice = false) {
    for (int i = 0; i < 200 && results.empty(); ++i) {
      Tick();
      AnswerAll(reverse, twice);
    }
    EXPECT_EQ(results.size(), 1u);
    if (results.empty()) results.emplace_back();
    return results.front();
  }
  bool Logged(const std::string& text) const {
    for (const std::string& line : log) {
      if (line.find(text) != std::string::npos) return true;
    }
    return false;
  }
};

void Feed(Harness& h, const std::string& job_id, size_t round0_batches = 2) {
  const World& w = World::Get();
  h.table.OnArrangement(In(w.src_key, w.src));
  h.table.OnArrangement(In(w.dst_key, w.dst));
  h.table.OnRequest(MakeRequest(job_id), h.now);
  for (Batch& b : Round0(job_id, round0_batches)) h.table.OnHypotheses(std::move(b), h.now);
}

TEST(JobTable, TheWorldTakesEveryRound) {
  const World& w = World::Get();
  ASSERT_GT(w.set.hypotheses.size(), 300u);  // several batches per round
  ASSERT_TRUE(w.expected.aligned);
  EXPECT_LT(w.expected.hypotheses_scored, w.expected.hypotheses_kept);  // clustered
}

TEST(JobTable, RequestToResultThroughEveryRoundWithinCapacity) {
  Harness h;
  h.Join("a", 2);
  h.Join("b", 1);
  Feed(h, "job");
  h.Tick();
  // Round 1 is out at once, to both scorers, up to their capacity and no further.
  EXPECT_EQ(h.rounds, (std::set<uint32_t>{1}));
  EXPECT_EQ(h.held["a"].size(), 2u);
  EXPECT_EQ(h.held["b"].size(), 1u);
  EXPECT_TRUE(h.Logged("job 'job' round 1: "));
  // Nothing more goes out while they hold all they can.
  h.Tick();
  EXPECT_EQ(h.written, 3u);

  const Result& r = h.RunToResult();
  ExpectSameAsAlign(r);
  EXPECT_EQ(h.rounds, (std::set<uint32_t>{1, 2, wire::kRefineRound}));
  EXPECT_TRUE(h.Logged("job 'job' round 2: "));
  EXPECT_TRUE(h.Logged("job 'job' refinement: "));
  EXPECT_TRUE(h.Logged("job 'job' ok: score "));
  EXPECT_EQ(r.scorers_used, 2u);
  EXPECT_EQ(r.result.times.interpret_src_ms, 1);
  EXPECT_EQ(r.result.times.hypothesize_ms, 2);
  // Over: every batch written is withdrawn, and the job is forgotten but its id remembered.
  EXPECT_EQ(h.withdrawn, h.written);
  EXPECT_EQ(h.table.jobs_in_flight(), 0u);
  h.table.OnRequest(MakeRequest("job"), h.now);
  EXPECT_EQ(h.table.jobs_in_flight(), 0u);
  EXPECT_TRUE(h.drops.empty());
}

TEST(JobTable, LostScorerBatchesAreReassigned) {
  Harness h;
  h.Join("a", 2);
  h.Join("b", 2);
  Feed(h, "job");
  h.Tick();
  ASSERT_EQ(h.held["a"].size(), 2u);
  std::vector<Batch> lost = h.held["a"];
  // b answers, a dies mid-batch: its two batches go to b on the next tick, attempt 1.
  const std::vector<Batch> b_held = std::exchange(h.held["b"], {});
  for (const Batch& b : b_held) h.table.OnScores(Answer(b));
  h.Kill("a");
  EXPECT_TRUE(h.Logged("scorer a lost: reassigning 2 batches"));
  h.Tick();
  std::set<uint32_t> again;
  for (const Batch& b : h.held["b"]) {
    if (b.attempt == 1) again.insert(b.batch_index);
  }
  EXPECT_EQ(again, (std::set<uint32_t>{lost[0].batch_index, lost[1].batch_index}));
  EXPECT_TRUE(h.Logged("job 'job' round 1 batch " + std::to_string(lost[0].batch_index) +
                       " reassigned to b (attempt 1)"));
  // The lost scorer's late answer, if it ever comes, and b's answer to the same batch count
  // once between them.
  h.table.OnScores(Answer(lost[0]));
  auto& mine = h.held["b"];
  for (auto it = mine.begin(); it != mine.end(); ++it) {
    if (it->batch_index == lost[0].batch_index) {
      h.table.OnScores(Answer(*it));
      mine.erase(it);
      break;
    }
  }

  const Result& r = h.RunToResult();
  ExpectSameAsAlign(r);
  EXPECT_EQ(r.scorers_used, 2u);  // a's late answer was the first for its batch
}

TEST(JobTable, DuplicateScoreBatchesCountOnce) {
  Harness h;
  h.Join("a", 3);
  Feed(h, "job");
  ExpectSameAsAlign(h.RunToResult(false, /*twice=*/true));
  EXPECT_TRUE(h.drops.empty());
}

TEST(JobTable, ScoresWithOtherIdsAreDropped) {
  Harness h;
  h.Join("a", 1);
  Feed(h, "job");
  h.Tick();
  ASSERT_EQ(h.held["a"].size(), 1u);
  Scores s = Answer(h.held["a"][0]);
  s.scores.pop_back();
  h.table.OnScores(s);
  ASSERT_EQ(h.drops.size(), 1u);
  EXPECT_NE(h.drops[0].find("mapalign/scores: scores of batch 0 of job 'job' from a: ids differ"),
            std::string::npos)
      << h.drops[0];
  // The batch is still owed: the right answer completes the job as usual.
  ExpectSameAsAlign(h.RunToResult());
}

TEST(JobTable, MapThatNeverArrivesTimesOutAtTheDeadline) {
  const World& w = World::Get();
  Harness h;
  h.Join("a", 2);
  h.table.OnArrangement(In(w.src_key, w.src));
  h.table.OnRequest(MakeRequest("late", 5000), h.now);
  for (Batch& b : Round0("late", 1)) h.table.OnHypotheses(std::move(b), h.now);
  h.now = 1000 + 5000;  // the deadline itself: not yet over
  h.Tick();
  EXPECT_TRUE(h.results.empty());
  EXPECT_EQ(h.written, 0u);
  h.now += 1;
  h.Tick();
  ASSERT_EQ(h.results.size(), 1u);
  const Result& r = h.results[0];
  EXPECT_EQ(r.job_id, "late");
  EXPECT_EQ(r.status, "timeout");
  EXPECT_EQ(r.error_kind, Error::Kind::kInternal);
  EXPECT_EQ(r.error, "timed out after 5000 ms: map " + w.dst_key.ToString() +
                         " never arrived (no arrangement)");
  EXPECT_TRUE(h.Logged("job 'late' timeout: timed out after 5000 ms"));
  EXPECT_EQ(h.table.jobs_in_flight(), 0u);
}

TEST(JobTable, OtherJobsFinishBesideOneThatTimesOut) {
  Harness h;
  h.Join("a", 2);
  h.table.OnRequest(MakeRequest("stuck", 100), h.now);  // its hypotheses never come
  Feed(h, "fine");
  for (int i = 0; i < 300 && h.results.size() < 2; ++i) {
    h.Tick();
    h.AnswerAll();
  }
  ASSERT_EQ(h.results.size(), 2u);
  std::map<std::string, Result> by_job;
  for (const Result& r : h.results) by_job[r.job_id] = r;
  EXPECT_EQ(by_job["stuck"].status, "timeout");
  EXPECT_EQ(by_job["stuck"].error, "timed out after 100 ms: no hypotheses from a hypothesizer");
  ExpectSameAsAlign(by_job["fine"]);
}

TEST(JobTable, BadConfigGetsAnErrorResultAtOnce) {
  Harness h;
  Request r = MakeRequest("bad");
  r.config = "no such field: 1";
  h.table.OnRequest(r, h.now);
  Outbox out = h.table.TakeOutbox();
  ASSERT_EQ(out.results.size(), 1u);
  EXPECT_EQ(out.results[0].status, "error");
  EXPECT_EQ(out.results[0].error_kind, Error::Kind::kConfig);
  EXPECT_EQ(out.results[0].error.rfind("request config: ", 0), 0u);
  EXPECT_EQ(out.results[0].error.find("request config", 1), std::string::npos)
      << "the prefix repeats: " << out.results[0].error;
  ASSERT_EQ(h.drops.size(), 1u);
  EXPECT_EQ(h.drops[0].rfind("mapalign/requests: request 'bad': ", 0), 0u);
}

// A request without a config gets the pipeline's defaults; the refinement work carries their
// refinement part spelled out (a scorer refuses a refinement batch without options).
TEST(JobTable, AnEmptyConfigMeansTheDefaults) {
  const World& w = World::Get();
  Harness h;
  h.Join("a", 2);
  h.table.OnArrangement(In(w.src_key, w.src));
  h.table.OnArrangement(In(w.dst_key, w.dst));
  Request r = MakeRequest("plain");
  r.config = "";
  h.table.OnRequest(r, h.now);
  for (Batch& b : Round0("plain", 1)) h.table.OnHypotheses(std::move(b), h.now);
  const std::string defaults = wire::RefinementToText(DefaultOptions().refinement());
  size_t refinement_batches = 0;
  for (int i = 0; i < 200 && h.results.empty(); ++i) {
    h.Tick();
    for (const auto& [id, batches] : h.held) {
      for (const Batch& b : batches) {
        if (b.round != wire::kRefineRound) continue;
        ++refinement_batches;
        EXPECT_EQ(b.options, defaults);
      }
    }
    h.AnswerAll();
  }
  ASSERT_EQ(h.results.size(), 1u);
  EXPECT_GT(refinement_batches, 0u);
  const AlignmentResult want = AlignArrangements(w.src, w.dst, DefaultOptions());
  const Result& got = h.results[0];
  ASSERT_EQ(got.status, want.aligned ? "ok" : "no_alignment") << got.error;
  EXPECT_EQ(got.result.transform.m, want.transform.m);
  EXPECT_EQ(got.result.score, want.score);
  EXPECT_EQ(got.result.hypotheses_scored, want.hypotheses_scored);
}

TEST(JobTable, ResultIsTheSameWhateverTheOrderOfInputs) {
  const World& w = World::Get();
  {  // hypotheses before their request (kept early), arrangements last, batches reversed
    Harness h;
    h.Join("a", 1);
    std::vector<Batch> round0 = Round0("job", 3);
    std::reverse(round0.begin(), round0.end());
    for (Batch& b : round0) h.table.OnHypotheses(std::move(b), h.now);
    h.table.OnRequest(MakeRequest("job"), h.now);
    h.Tick();
    EXPECT_EQ(h.written, 0u);  // no arrangements yet
    h.table.OnArrangement(In(w.dst_key, w.dst));
    h.table.OnArrangement(In(w.src_key, w.src));
    ExpectSameAsAlign(h.RunToResult());
  }
  {  // no scorer until the job is planned; three of them, answers in reverse order
    Harness h;
    Feed(h, "job", 1);
    h.Tick();
    EXPECT_EQ(h.written, 0u);
    h.Join("c", 3);
    h.Join("b", 1);
    h.Join("a", 2);
    ExpectSameAsAlign(h.RunToResult(/*reverse=*/true));
  }
  {  // scorers come and go between rounds
    Harness h;
    h.Join("a", 1);
    Feed(h, "job", 4);
    for (int i = 0; i < 200 && h.results.empty(); ++i) {
      h.Tick();
      if (i == 1) h.Join("b", 2);
      if (i == 3 && h.Holds("a")) h.Kill("a");
      if (i == 5) h.Join("a", 1);
      h.AnswerAll(i % 2 == 1);
    }
    ASSERT_EQ(h.results.size(), 1u);
    ExpectSameAsAlign(h.results[0]);
  }
}

}  // namespace
}  // namespace mapalign::coordinator

namespace mapalign::coordinator {
namespace {

Scores Failure(const Batch& work, const std::string& why) {
  Scores s;
  s.job_id = work.job_id;
  s.round = work.round;
  s.batch_index = work.batch_index;
  s.scorer_id = work.scorer_id;
  s.attempt = work.attempt;
  s.incarnation = work.incarnation;
  s.error = why;
  return s;
}

// A scorer whose stage code throws on a batch says why; the batch goes to another scorer.
TEST(JobTable, BatchAScorerFailedOnGoesToAnotherScorer) {
  Harness h(nullptr, 9);
  h.Join("a", 1);
  h.Join("b", 1);
  Feed(h, "job");
  h.Tick();
  ASSERT_EQ(h.held["a"].size(), 1u);
  const Batch bad = std::exchange(h.held["a"], {})[0];
  EXPECT_EQ(bad.incarnation, 9u);
  Scores stale = Failure(bad, "old news");
  stale.attempt = 5;  // not this assignment: ignored
  h.table.OnScores(stale);
  h.table.OnScores(Failure(bad, "scoring: boom"));
  EXPECT_TRUE(h.Logged("round 1 batch " + std::to_string(bad.batch_index) +
                       " failed on a (failure 1): scoring: boom"));
  EXPECT_FALSE(h.Logged("old news"));
  for (const Batch& b : std::exchange(h.held["b"], {})) h.table.OnScores(Answer(b));
  h.Tick();
  bool retried_on_b = false;
  for (const Batch& b : h.held["b"]) {
    retried_on_b = retried_on_b || (b.batch_index == bad.batch_index && b.attempt == 1);
  }
  EXPECT_TRUE(retried_on_b) << "the batch went back to the scorer that failed on it";
  ExpectSameAsAlign(h.RunToResult());
}

// ...and a batch that failed on two scorers fails its job with their reason (it was handed on
// from scorer to scorer, and each one that took it died).
TEST(JobTable, BatchFailedOnTwoScorersFailsItsJobWithTheReason) {
  Harness h;
  h.Join("a", 1);
  h.Join("b", 1);
  Feed(h, "job");
  h.Tick();
  const Batch bad = std::exchange(h.held["a"], {})[0];
  h.table.OnScores(Failure(bad, "scoring context: boom"));
  for (const Batch& b : std::exchange(h.held["b"], {})) h.table.OnScores(Answer(b));
  h.Tick();
  Batch again;
  for (const Batch& b : h.held["b"]) {
    if (b.batch_index == bad.batch_index) again = b;
  }
  ASSERT_EQ(again.attempt, 1u);
  h.table.OnScores(Failure(again, "scoring context: boom"));
  h.Tick();
  ASSERT_EQ(h.results.size(), 1u);
  const Result& r = h.results[0];
  EXPECT_EQ(r.status, "error");
  EXPECT_EQ(r.error_kind, Error::Kind::kInput);
  EXPECT_EQ(r.error, "round 1 batch " + std::to_string(bad.batch_index) +
                         " failed on 2 scorers: scoring context: boom");
  EXPECT_EQ(h.table.jobs_in_flight(), 0u);
}

TEST(JobTable, HypothesisNamingAFaceBeyondTheArrangementsFailsItsJob) {
  const World& w = World::Get();
  Harness h;
  h.Join("a", 1);
  h.table.OnArrangement(In(w.src_key, w.src));
  h.table.OnArrangement(In(w.dst_key, w.dst));
  h.table.OnRequest(MakeRequest("job"), h.now);
  std::vector<Batch> round0 = Round0("job", 1);
  round0[0].hypotheses[3].dst_face = 1 << 30;
  h.table.OnHypotheses(std::move(round0[0]), h.now);
  h.Tick();
  ASSERT_EQ(h.results.size(), 1u);
  EXPECT_EQ(h.results[0].status, "error");
  EXPECT_NE(h.results[0].error.find("face index beyond the arrangements"), std::string::npos)
      << h.results[0].error;
}

// Results echo the request's identity; another client's request with a job id in use is
// refused on its own key, and the first client's job goes on as if nothing happened.
TEST(JobTable, SameJobIdFromAnotherClientIsRejectedAndTheFirstJobIsUntouched) {
  Harness h;
  h.Join("a", 2);
  Feed(h, "job");
  Request other = MakeRequest("job");
  other.client = "intruder";
  other.src_map_id = "elsewhere";
  h.table.OnRequest(other, h.now);
  h.Tick();
  ASSERT_EQ(h.results.size(), 1u);
  const Result rejected = h.results[0];
  EXPECT_EQ(rejected.job_id, "job");
  EXPECT_EQ(rejected.client, "intruder");
  EXPECT_EQ(rejected.src_map_id, "elsewhere");
  EXPECT_EQ(rejected.status, "error");
  EXPECT_EQ(rejected.error_kind, Error::Kind::kUsage);
  EXPECT_EQ(rejected.error,
            "job id 'job' is already used by another client ('test'): job ids must be unique");
  h.results.clear();
  const Result& r = h.RunToResult();
  ExpectSameAsAlign(r);
  const World& w = World::Get();
  EXPECT_EQ(r.client, "test");
  EXPECT_EQ(r.src_map_id, w.src_key.map_id);
  EXPECT_EQ(r.src_version, w.src_key.version);
  EXPECT_EQ(r.dst_map_id, w.dst_key.map_id);
  EXPECT_EQ(r.dst_version, w.dst_key.version);
  // After it finished too.
  h.table.OnRequest(other, h.now);
  h.Tick();
  ASSERT_EQ(h.results.size(), 2u);
  EXPECT_EQ(h.results[1].client, "intruder");
}

// A coordinator killed with one job answered and one in flight: the restarted table (same
// journal, new incarnation) republishes the answered one unchanged, never computes it again
// when its request and hypotheses arrive anew (TRANSIENT_LOCAL redelivers them), and
// finishes the one in flight with the result `align` gives.
TEST(JobTable, RestartedTableResumesJobsInFlightAndKeepsPublishedResults) {
  MemoryJournal journal;
  Result first;
  {
    Harness h(&journal, 1);
    h.Join("a", 2);
    Feed(h, "answered");
    first = h.RunToResult();
    ExpectSameAsAlign(first);
    h.table.OnRequest(MakeRequest("in-flight"), h.now);
    for (Batch& b : Round0("in-flight", 2)) h.table.OnHypotheses(std::move(b), h.now);
    h.Tick();
    h.AnswerAll();
    h.Tick();
    ASSERT_EQ(h.results.size(), 1u);
  }
  Harness h(&journal, 2);
  h.now = 20000;  // before the job's deadline (61000)
  h.table.Recover(h.now);
  EXPECT_TRUE(h.Logged("recovered from the journal: 1 jobs in flight, 1 results republished"));
  EXPECT_EQ(h.table.jobs_in_flight(), 1u);
  h.Join("a", 2);
  Feed(h, "answered");  // ignored: answered before
  Feed(h, "in-flight", 2);
  std::map<std::string, std::vector<Result>> by_job;
  for (int i = 0; i < 300 && h.table.jobs_in_flight() > 0; ++i) {
    h.Tick();
    h.AnswerAll();
  }
  h.Tick();
  for (const Result& r : h.results) by_job[r.job_id].push_back(r);
  ASSERT_EQ(by_job["answered"].size(), 1u);  // the republication, unchanged
  EXPECT_EQ(by_job["answered"][0].status, first.status);
  EXPECT_EQ(by_job["answered"][0].result.transform.m, first.result.transform.m);
  EXPECT_EQ(by_job["answered"][0].result.times.total_ms, first.result.times.total_ms);
  ASSERT_EQ(by_job["in-flight"].size(), 1u);
  ExpectSameAsAlign(by_job["in-flight"][0]);
  EXPECT_EQ(h.incarnations, (std::set<uint64_t>{2}));
  EXPECT_FALSE(h.Logged("already has its result"));
}

// Deadlines are journaled as absolute times: a restart does not give a job more time, so the
// client hears its timeout before giving up itself.
TEST(JobTable, ResumedJobKeepsItsDeadline) {
  MemoryJournal journal;
  {
    Harness h(&journal);
    h.table.OnRequest(MakeRequest("slow", 5000), h.now);  // 1000 + 5000
  }
  Harness h(&journal);
  h.now = 4000;
  h.table.Recover(h.now);
  h.Tick();
  EXPECT_TRUE(h.results.empty());
  h.now = 6001;
  h.Tick();
  ASSERT_EQ(h.results.size(), 1u);
  EXPECT_EQ(h.results[0].status, "timeout");
  EXPECT_EQ(h.results[0].client, "test");
  // A published result is final: the same job never gets another.
  h.table.OnRequest(MakeRequest("slow", 5000), h.now);
  h.Tick();
  EXPECT_EQ(h.results.size(), 1u);
  EXPECT_EQ(journal.LatestResults(10).size(), 1u);
}

// Late joiners can read a result for a minute: kept by count alone, the results filled at the
// pace of the jobs (minutes for a fleet), and the coordinator's memory with them.
TEST(JobTable, ResultsAreWithdrawnAMinuteAfterTheyAreShown) {
  Harness h;
  h.Join("s", 4);
  Feed(h, "job");
  const Result r = h.RunToResult();
  const double shown = h.now;  // at most this
  h.table.Tick(shown + JobTable::kResultsKeptMs - 1000);
  EXPECT_TRUE(h.table.TakeOutbox().results_withdrawn.empty());
  h.table.Tick(shown + JobTable::kResultsKeptMs + 1);
  const Outbox out = h.table.TakeOutbox();
  ASSERT_EQ(out.results_withdrawn.size(), 1u);
  EXPECT_EQ(out.results_withdrawn[0], std::make_pair(std::string("job"), r.client));
  h.table.Tick(shown + 2 * JobTable::kResultsKeptMs);
  EXPECT_TRUE(h.table.TakeOutbox().results_withdrawn.empty());
}

TEST(JobTable, MemoryJournalKeepsTheLatestResults) {
  MemoryJournal journal(2);
  for (const char* id : {"a", "b", "c"}) {
    JournaledJob j;
    j.request.job_id = id;
    j.request.client = "x";
    journal.AddJob(j);
  }
  EXPECT_EQ(journal.InFlight().size(), 3u);
  EXPECT_EQ(journal.InFlight()[0].request.job_id, "a");
  for (const char* id : {"a", "b", "c"}) {
    Result r;
    r.job_id = id;
    r.client = "x";
    journal.AddResult(r);
  }
  EXPECT_TRUE(journal.InFlight().empty());
  EXPECT_FALSE(journal.ClientOf("a").has_value());  // forgotten beyond 2
  EXPECT_EQ(journal.ClientOf("c").value_or(""), "x");
  const std::vector<Result> latest = journal.LatestResults(5);
  ASSERT_EQ(latest.size(), 2u);
  EXPECT_EQ(latest[0].job_id, "b");
  EXPECT_EQ(latest[1].job_id, "c");
}

}  // namespace
}  // namespace mapalign::coordinator

namespace mapalign::coordinator {
namespace {

// A restarted coordinator reads every job's round-0 batches at once, often before the
// requests: all of them wait (256 kept dropped the rest, whose jobs hung until the timeout).
TEST(JobTable, ManyRoundZeroBatchesBeforeTheirRequestsAllWait) {
  const World& w = World::Get();
  Harness h;
  h.Join("a", 1);
  h.table.OnArrangement(In(w.src_key, w.src));
  h.table.OnArrangement(In(w.dst_key, w.dst));
  const int jobs = 300;  // more than the 256 batches once kept, within kEarlyHypotheses
  for (int i = 0; i < jobs; ++i) {
    for (Batch& b : Round0("j" + std::to_string(i), 1)) h.table.OnHypotheses(std::move(b), h.now);
  }
  for (int i = 0; i < jobs; ++i) h.table.OnRequest(MakeRequest("j" + std::to_string(i)), h.now);
  h.Tick();
  int planned = 0;
  for (const std::string& line : h.log) planned += line.find("' round 1: ") != std::string::npos;
  EXPECT_EQ(planned, jobs);
}

}  // namespace
}  // namespace mapalign::coordinator
