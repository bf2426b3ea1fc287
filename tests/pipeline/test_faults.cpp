// Issue 8: any process can die, any sample can be hostile. Real processes on loopback DDS:
// a sample of every bad kind on every input topic, written with a plain Cyclone writer, and
// a coordinator killed mid-job and restarted on its journal. Every node must go on answering
// with the result `mapalign align` gives, and no published result may change.
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "cluster.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/dds.h"

namespace mapalign::testing {
namespace {

std::string Align(Cluster& c, const std::pair<std::string, std::string>& pair) {
  const Finished f = c.RunCli({"align", pair.first, pair.second});
  EXPECT_EQ(f.exit_code, 0) << f.err << f.out;
  return WithoutTimes(f.out);
}

std::vector<std::string> Submit(const Cluster& c, const std::pair<std::string, std::string>& pair,
                                double timeout_s = 40) {
  return {"submit",
          pair.first,
          pair.second,
          "--domain",
          std::to_string(c.domain()),
          "--timeout",
          std::to_string(timeout_s)};
}

// One writer per topic, kept for the whole test (its samples stay available until the end).
class Injector {
 public:
  explicit Injector(int domain) : participant_(domain) {}
  template <class T>
  void Write(const dds_topic_descriptor_t* desc, const char* name, const T& sample,
             uint32_t readers) {
    auto& [topic, writer] = writers_[name];
    if (!writer) {
      topic = std::make_unique<wire::Topic>(participant_, desc, name);
      writer = std::make_unique<wire::Writer>(*topic);
      ASSERT_TRUE(writer->WaitMatched(readers, 10000)) << name;
    }
    writer->Write(&sample);
  }

 private:
  wire::Participant participant_;
  std::map<std::string, std::pair<std::unique_ptr<wire::Topic>, std::unique_ptr<wire::Writer>>>
      writers_;
};

TEST(Faults, PoisonSamplesOnEveryTopicLeaveEveryNodeAnswering) {
  Cluster c(70, "poison");
  const auto pair = WritePair(c.dir(), 3);
  const auto fresh = WritePair(c.dir(), 4);  // interpreted only after the poison
  const std::string want = Align(c, pair), want_fresh = Align(c, fresh);
  std::map<std::string, pid_t> nodes;
  nodes["coordinator"] = c.Start("mapalign-coordinator", {}, "coordinator");
  nodes["interpreter"] = c.Start("mapalign-interpreter", {}, "interpreter");
  nodes["hypothesizer"] = c.Start("mapalign-hypothesizer", {}, "hypothesizer");
  nodes["scorer1"] = c.Start("mapalign-scorer", {"--id", "s1"}, "scorer1");
  {
    const Finished got = c.RunCli(Submit(c, pair));  // the pair's arrangements now cached
    ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
    ASSERT_EQ(WithoutTimes(got.out), want);
  }
  proto::AlignOptions defaults = DefaultOptions();
  const MapImage src_image = LoadMapFile(pair.first, defaults).image;
  const MapImage dst_image = LoadMapFile(pair.second, defaults).image;
  // The interpreter options the pair's job carries: with the reading scale submit chose.
  defaults = PairOptions(defaults, DetailOf(src_image, defaults.interpreter()),
                         DetailOf(dst_image, defaults.interpreter()));
  // The pair is read alike: both maps' arrangements have the one key.
  const uint64_t interpreter =
      wire::InterpreterConfigVersion(MapReadingOptions(defaults.interpreter(), MapRole::kSource));
  const uint64_t src_version = wire::ContentVersion(src_image);
  const uint64_t dst_version = wire::ContentVersion(dst_image);

  // Each bad sample on its own key: a writer keeps the last sample per key (KEEP_LAST 1), so
  // two written at once on one key may reach the readers as one.
  Injector in(c.domain());
  char id[] = "poison", id2[] = "poison2", id3[] = "poison3", empty[] = "", s1[] = "s1";
  char bad_config[] = "this is { not a config";
  std::string src_id = pair.first, dst_id = pair.second;
  // The smallest gate ValidateOptions accepts (1e-9 is refused now): with points spread far
  // apart it would still ask a scorer's refinement for a huge grid, and the stage code must cope.
  proto::AlignOptions tiny = defaults;
  tiny.mutable_refinement()->set_gate_px(0.01);
  std::string tiny_gate = wire::RefinementToText(tiny.refinement());
  const double nan = std::nan("");

  // mapalign/maps: fewer pixels than declared; a size beyond the limit; a drawn wall far out.
  {
    uint8_t pixels[5] = {0};
    mapalign_wire_MapSample m{};
    m.map_id = id;
    m.width = m.height = 10;
    m.pixels._buffer = pixels;
    m.pixels._length = m.pixels._maximum = 5;
    in.Write(&mapalign_wire_MapSample_desc, wire::kMapsTopic, m, 1);
    m.map_id = id2;
    m.width = m.height = 100000;
    in.Write(&mapalign_wire_MapSample_desc, wire::kMapsTopic, m, 1);
    MapImage small;
    small.width = small.height = 16;
    small.pixels.assign(256, 255);
    small.drawn_walls = {{{0, 0}, {1e15, 3}}};
    wire::MapOut far("poison-walls", wire::ContentVersion(small), small);
    in.Write(&mapalign_wire_MapSample_desc, wire::kMapsTopic, *far.sample(), 1);
  }
  // mapalign/requests: a config that does not parse; no timeout.
  {
    mapalign_wire_AlignmentRequest r{};
    r.job_id = id;
    r.src_map_id = r.dst_map_id = id;
    r.config = bad_config;
    r.client = empty;
    r.timeout_ms = 1000;
    in.Write(&mapalign_wire_AlignmentRequest_desc, wire::kRequestsTopic, r, 3);
    r.job_id = id2;
    r.timeout_ms = 0;
    in.Write(&mapalign_wire_AlignmentRequest_desc, wire::kRequestsTopic, r, 3);
  }
  // mapalign/arrangements: the pair's own arrangement keys with a finite negative area weight
  // (what took down every scorer in turn), a wall point at 1e12 (the point grid's allocation),
  // a vertex at -1e9, a neighbor out of range.
  {
    const Arrangement good = [] {
      Arrangement a;
      a.image_width = 100;
      a.image_height = 80;
      Face f;
      f.polygon = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
      f.area = 100;
      f.occupancy = 0.1;
      f.ombb = {Point{0, 0}, Point{10, 0}, Point{10, 10}, Point{0, 10}};
      f.center = {5, 5};
      f.area_weight = 1;
      a.faces = {f};
      a.wall_points = {{1, 1}, {2, 2}};
      return a;
    }();
    auto send = [&](const Arrangement& a, const std::string& map_id, uint64_t version) {
      wire::ArrangementOut out({map_id, version, interpreter}, a, 1);
      in.Write(&mapalign_wire_ArrangementSample_desc, wire::kArrangementsTopic, *out.sample(), 3);
    };
    Arrangement a = good;
    a.faces[0].area_weight = -0.25;
    send(a, src_id, src_version);
    a = good;
    a.wall_points.push_back({1e12, 5});
    send(a, dst_id, dst_version);
    a = good;
    a.faces[0].polygon[1] = {-1e9, 0};
    send(a, "poison", 1);
    a = good;
    a.faces[0].neighbors = {9};
    send(a, "poison", 2);
    a = good;
    a.faces[0].center.x = nan;
    send(a, "poison", 3);
  }
  // mapalign/hypotheses: a huge matrix; face indices that do not match the ids.
  {
    uint32_t ids[2] = {1, 2};
    double matrices[12] = {1, 0, 1e300, 0, 1, 0, 1, 0, 0, 0, 1, 0};
    int32_t faces[2] = {0, 0};
    mapalign_wire_HypothesisBatch b{};
    b.job_id = id;
    b.src_map_id = b.dst_map_id = id;
    b.scorer_id = b.error = b.options = empty;
    b.batch_count = 1;
    b.ids._buffer = ids;
    b.ids._length = b.ids._maximum = 2;
    b.matrices._buffer = matrices;
    b.matrices._length = b.matrices._maximum = 12;
    b.src_faces._buffer = b.dst_faces._buffer = faces;
    b.src_faces._length = b.src_faces._maximum = 2;
    b.dst_faces._length = b.dst_faces._maximum = 2;
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kHypothesesTopic, b, 1);
    b.job_id = id2;
    b.slot = 1;
    b.dst_faces._length = 1;
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kHypothesesTopic, b, 1);
  }
  // mapalign/work, assigned to s1: a huge matrix; no such round; a refinement batch of the
  // cached pair with options that do not parse, and one with a gate of 1e-9 px.
  {
    uint32_t ids[1] = {1};
    double matrices[6] = {1, 0, 1e300, 0, 1, 0};
    double starts[1] = {0.5};
    mapalign_wire_HypothesisBatch w{};
    w.job_id = id;
    w.src_map_id = w.dst_map_id = id;
    w.scorer_id = s1;
    w.error = w.options = empty;
    w.round = 1;
    w.batch_count = 4;
    w.ids._buffer = ids;
    w.ids._length = w.ids._maximum = 1;
    w.matrices._buffer = matrices;
    w.matrices._length = w.matrices._maximum = 6;
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kWorkTopic, w, 1);
    // Each in a slot of its own, as a writer keeps them (a slot that comes back with another
    // batch withdraws the one before).
    w.round = 7;
    w.batch_index = w.slot = 1;
    matrices[2] = 3;
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kWorkTopic, w, 1);
    w.round = wire::kRefineRound;
    w.batch_index = w.slot = 2;
    w.src_map_id = src_id.data();
    w.src_version = src_version;
    w.dst_map_id = dst_id.data();
    w.dst_version = dst_version;
    w.src_interpreter_config = w.dst_interpreter_config = interpreter;
    w.start_scores._buffer = starts;
    w.start_scores._length = w.start_scores._maximum = 1;
    w.options = bad_config;
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kWorkTopic, w, 1);
    w.batch_index = w.slot = 3;
    w.options = tiny_gate.data();
    in.Write(&mapalign_wire_HypothesisBatch_desc, wire::kWorkTopic, w, 1);
  }
  // mapalign/scores: fewer scores than ids; a NaN score; a failure report for no such job.
  {
    uint32_t ids[2] = {1, 2};
    double values[2] = {nan, 0.5};
    mapalign_wire_ScoreBatch sc{};
    sc.job_id = sc.scorer_id = id;
    sc.error = empty;
    sc.round = 1;
    sc.ids._buffer = ids;
    sc.ids._length = sc.ids._maximum = 2;
    sc.scores._buffer = values;
    sc.scores._length = sc.scores._maximum = 1;
    in.Write(&mapalign_wire_ScoreBatch_desc, wire::kScoresTopic, sc, 1);
    sc.job_id = id2;
    sc.scores._length = 2;
    in.Write(&mapalign_wire_ScoreBatch_desc, wire::kScoresTopic, sc, 1);
    sc.job_id = id3;
    char failed[] = "boom";
    sc.error = failed;
    sc.ids._length = sc.scores._length = 0;
    in.Write(&mapalign_wire_ScoreBatch_desc, wire::kScoresTopic, sc, 1);
  }
  // mapalign/scorers: capacity 0; absurd thread count.
  {
    mapalign_wire_ScorerStatus st{};
    st.scorer_id = id;
    st.host = empty;
    in.Write(&mapalign_wire_ScorerStatus_desc, wire::kScorersTopic, st, 1);
    st.scorer_id = id2;
    st.capacity = 1;
    st.threads = 1u << 30;
    in.Write(&mapalign_wire_ScorerStatus_desc, wire::kScorersTopic, st, 1);
  }
  // mapalign/results: no such status; a NaN matrix.
  {
    mapalign_wire_AlignmentResultSample r{};
    r.job_id = id;
    r.client = r.src_map_id = r.dst_map_id = empty;
    r.status = bad_config;
    r.error = r.reason = empty;
    in.Write(&mapalign_wire_AlignmentResultSample_desc, wire::kResultsTopic, r, 1);
    char ok[] = "ok";
    r.job_id = id2;
    r.status = ok;
    double matrix[6] = {nan, 0, 0, 0, 1, 0};
    r.matrix._buffer = matrix;
    r.matrix._length = r.matrix._maximum = 6;
    in.Write(&mapalign_wire_AlignmentResultSample_desc, wire::kResultsTopic, r, 1);
  }

  const std::map<std::string, std::vector<std::string>> expected{
      {"interpreter", {"maps", "requests"}},
      {"hypothesizer", {"requests", "arrangements", "results"}},
      {"scorer1", {"arrangements", "work"}},
      {"coordinator", {"requests", "arrangements", "hypotheses", "scores", "scorers"}}};
  for (const auto& [node, topics] : expected) {
    for (const std::string& topic : topics) {
      EXPECT_TRUE(c.WaitForLog(node, "dropped bad sample on mapalign/" + topic, 1, 5))
          << node << " did not drop the bad sample on " << topic << ":\n"
          << c.Log(node);
    }
  }
  EXPECT_TRUE(c.WaitForLog("scorer1", "area_weight -0.25", 1, 5)) << c.Log("scorer1");
  EXPECT_TRUE(c.WaitForLog("scorer1", "wall point not finite or beyond", 1, 5)) << c.Log("scorer1");
  // The refinement batch with a gate of 1e-9 px was done (the unknown job's answer ignored).
  EXPECT_TRUE(c.WaitForLog("scorer1", "job 'poison' refinement batch 3: 1 refined", 1, 10))
      << c.Log("scorer1");
  EXPECT_TRUE(c.WaitForLog("scorer1", "refinement batch 2 of job 'poison': ", 1, 10))
      << c.Log("scorer1");
  for (const auto& [name, pid] : nodes) EXPECT_TRUE(c.Alive(pid)) << name << " died";

  // Every node still answers, with the same result as ever: the pair cached before (the
  // scorer's arrangements were not replaced by the poisoned ones) and a pair never seen.
  for (const auto& [p, w] : {std::make_pair(pair, want), std::make_pair(fresh, want_fresh)}) {
    const Finished got = c.RunCli(Submit(c, p));
    ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator") << c.Log("scorer1");
    EXPECT_EQ(WithoutTimes(got.out), w);
  }
  for (const auto& [name, pid] : nodes) EXPECT_TRUE(c.Alive(pid)) << name << " died";
}

// Every result sample seen on mapalign/results, by job id.
class ResultLog {
 public:
  explicit ResultLog(int domain)
      : participant_(domain),
        topic_(participant_, &mapalign_wire_AlignmentResultSample_desc, wire::kResultsTopic),
        reader_(topic_) {}
  void Poll() {
    reader_.TakeEach<mapalign_wire_AlignmentResultSample>([&](const auto& s, const auto& info) {
      if (!info.valid_data) return;
      wire::Result r;
      std::string why;
      if (wire::FromWire(s, wire::Limits(), &r, &why)) seen_[r.job_id].push_back(r);
    });
  }
  const std::vector<wire::Result>& Of(const std::string& job_id) { return seen_[job_id]; }
  std::vector<std::string> Jobs() const {
    std::vector<std::string> out;
    for (const auto& [id, results] : seen_) out.push_back(id);
    return out;
  }

 private:
  wire::Participant participant_;
  wire::Topic topic_;
  wire::Reader reader_;
  std::map<std::string, std::vector<wire::Result>> seen_;
};

bool SameResult(const wire::Result& a, const wire::Result& b) {
  return a.status == b.status && a.error == b.error && a.client == b.client &&
         a.result.transform.m == b.result.transform.m && a.result.score == b.result.score &&
         a.result.times.total_ms == b.result.times.total_ms &&
         a.result.confidence == b.result.confidence &&
         a.result.has_estimate == b.result.has_estimate;
}

TEST(Faults, CoordinatorKilledMidJobResumesFromItsJournal) {
  Cluster c(71, "kill_coordinator");
  const auto first = WritePair(c.dir(), 0);
  const auto pair = WritePair(c.dir(), 1);
  const std::string want_first = Align(c, first), want = Align(c, pair);
  ResultLog results(c.domain());
  const std::vector<std::string> coordinator{"--journal", c.dir() + "/journal.sqlite"};
  pid_t victim = c.Start("mapalign-coordinator", coordinator, "coordinator");
  c.Start("mapalign-interpreter", {}, "interpreter");
  c.Start("mapalign-hypothesizer", {}, "hypothesizer");
  const std::vector<std::string> slow{"--capacity", "1", "--delay-ms", "250"};
  c.Start("mapalign-scorer", slow, "scorer1");
  c.Start("mapalign-scorer", slow, "scorer2");
  {
    const Finished got = c.RunCli(Submit(c, first));
    ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
    ASSERT_EQ(WithoutTimes(got.out), want_first);
  }
  results.Poll();
  ASSERT_EQ(results.Jobs().size(), 1u);
  const std::string answered = results.Jobs()[0];
  const wire::Result before = results.Of(answered).at(0);

  const pid_t submit = c.StartCli(Submit(c, pair), "submit");
  ASSERT_TRUE(c.WaitForLog("coordinator", "refinement: ", 2, 40)) << c.Log("coordinator");
  c.Kill(victim, SIGKILL);
  victim = c.Start("mapalign-coordinator", coordinator, "coordinator2");
  const Finished got = c.Wait(submit, 60);
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator2");
  EXPECT_EQ(WithoutTimes(got.out), want);
  const std::string log = c.Log("coordinator2");
  EXPECT_EQ(Count(log, "recovered from the journal: 1 jobs in flight, 1 results republished"), 1)
      << log;
  EXPECT_EQ(Count(log, "' ok: score"), 1) << log;  // the job in flight, not the answered one
  EXPECT_EQ(Count(log, "already has its result"), 0) << log;
  // The result published before the kill is unchanged: republished as it was, never replaced.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  results.Poll();
  for (const wire::Result& r : results.Of(answered)) {
    EXPECT_TRUE(SameResult(r, before)) << r.status << " " << r.error;
  }
  // A late joiner (a client started now) gets both results from the new coordinator.
  ResultLog late(c.domain());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (late.Jobs().size() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    late.Poll();
  }
  EXPECT_EQ(late.Jobs().size(), 2u);
  ASSERT_FALSE(late.Of(answered).empty());
  EXPECT_TRUE(SameResult(late.Of(answered).back(), before));
}

}  // namespace
}  // namespace mapalign::testing

namespace mapalign::testing {
namespace {

// `launch` restarts a killed node (logging its new pid) and gives up on one that exits with a
// configuration error (3: here the coordinator's journal cannot be opened) instead of
// restarting it forever.
TEST(Faults, LaunchRestartsAKilledNodeAndGivesUpOnAConfigurationError) {
  Cluster c(72, "launch_restarts");
  const pid_t launch = c.Start("mapalign",
                               {"launch", "--domain", std::to_string(c.domain()), "--scorers", "1",
                                "--journal", "/nonexistent-dir/journal.sqlite"},
                               "launch");
  ASSERT_TRUE(c.WaitForLog("launch", "coordinator (pid ", 1, 20)) << c.Log("launch");
  EXPECT_TRUE(c.WaitForLog("launch", "exited with 3 (usage or configuration error", 1, 10))
      << c.Log("launch");
  ASSERT_TRUE(c.WaitForLog("launch", "started scorer 1 (pid ", 1, 5)) << c.Log("launch");
  std::string log = c.Log("launch");
  const size_t at = log.find("started scorer 1 (pid ");
  const pid_t scorer = std::stoi(log.substr(at + std::string("started scorer 1 (pid ").size()));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(scorer, SIGKILL);
  ASSERT_TRUE(c.WaitForLog("launch", "restarted scorer 1 (pid ", 1, 10)) << c.Log("launch");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  log = c.Log("launch");
  EXPECT_EQ(Count(log, "restarted coordinator"), 0) << log;  // never, however long
  EXPECT_EQ(Count(log, "restarted scorer 1 (pid "), 1) << log;
  EXPECT_NE(log.find("scorer 1 (pid " + std::to_string(scorer) + ") killed by signal 9"),
            std::string::npos)
      << log;
  c.Kill(launch, SIGTERM);
  EXPECT_EQ(c.Wait(launch, 15).exit_code, 0);
}

}  // namespace
}  // namespace mapalign::testing
