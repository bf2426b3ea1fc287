// The distributed pipeline end to end: real processes on loopback DDS, each test on its own
// domain. Every result is compared with `mapalign align` on the same files and config: same
// JSON except the wall times (same matrix bits, same score, same counts).
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "cluster.h"
#include "floor_plan.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/dds.h"

namespace mapalign::testing {
namespace {

// One scorer batch takes at least this long in the tests that need a job in flight.
const std::vector<std::string> kSlowScorer{"--capacity", "1", "--delay-ms", "250"};

std::string Align(Cluster& c, const std::pair<std::string, std::string>& pair) {
  const Finished f = c.RunCli({"align", pair.first, pair.second});
  EXPECT_EQ(f.exit_code, 0) << f.err << f.out;  // the synthetic pairs align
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

TEST(Pipeline, SubmitPrintsTheSameResultAsAlign) {
  Cluster c(41, "end_to_end");
  const auto pair = WritePair(c.dir(), 0);
  const std::string want = Align(c, pair);
  c.StartPipeline(1);
  const Finished got = c.RunCli(Submit(c, pair));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
  EXPECT_NE(got.out.find("\"times_ms\""), std::string::npos);
  // Refinement ran on the scorer, not in the coordinator: the 16 best by match score and those
  // of the next ones whose walls agree better, one batch each.
  const std::string log = c.Log("coordinator");
  const size_t at = log.find("refinement: ");
  ASSERT_NE(at, std::string::npos) << log;
  const int candidates = std::atoi(log.c_str() + at + 12);
  EXPECT_GE(candidates, 16) << log;
  EXPECT_EQ(Count(log, "refinement: " + std::to_string(candidates) + " candidates in " +
                           std::to_string(candidates) + " batches"),
            1)
      << log;
  EXPECT_EQ(Count(c.Log("scorer1"), " refined in "), candidates) << c.Log("scorer1");
  // Again, warm: the arrangements are cached, so the hypotheses often reach the coordinator
  // before the request does; they must wait for it, not be lost.
  for (int i = 0; i < 3; ++i) {
    const Finished again = c.RunCli(Submit(c, pair, 10));
    ASSERT_EQ(again.exit_code, 0) << again.err << c.Log("coordinator");
    EXPECT_EQ(WithoutTimes(again.out), want);
  }
  // Many pairs from one client: one JSON line per pair, in the file's order.
  const auto other = WritePair(c.dir(), 2);
  const std::string want_other = Align(c, other);
  const std::string pairs = c.dir() + "/pairs.txt";
  {
    std::ofstream f(pairs);
    f << "# src dst\n"
      << pair.first << " " << pair.second << "\n\n"
      << other.first << " " << other.second << "\n";
  }
  const Finished batch = c.RunCli(
      {"submit", "--pairs", pairs, "--domain", std::to_string(c.domain()), "--timeout", "30"});
  ASSERT_EQ(batch.exit_code, 0) << batch.err << c.Log("coordinator");
  const size_t newline = batch.out.find('\n');
  ASSERT_NE(newline, std::string::npos) << batch.out;
  EXPECT_EQ(WithoutTimes(batch.out.substr(0, newline + 1)), want);
  EXPECT_EQ(WithoutTimes(batch.out.substr(newline + 1)), want_other);
}

// Maps of rooms many pixels across (read pooled) and a plan three times the size of the other
// map in pixels (pooled on its own, its arrangement under a key of its own, and searched in the
// window about their open spaces): the client chooses both, the job carries them, and the
// pipeline answers as align does.
TEST(Pipeline, PooledPairsAndWidenedWindowsGiveTheSameResultAsAlign) {
  Cluster c(68, "reading_scale");
  const MapImage full = Draw(OfficePlan());
  auto drawn = [&](double size) {
    Distortion d;
    d.similarity = {size, 0, 0, 0};
    d.width = static_cast<int>(full.width * size) + 1;
    d.height = static_cast<int>(full.height * size) + 1;
    return Distort(full, d);
  };
  const MapImage plan = drawn(2.5);
  auto part = [&](double scale) {
    Distortion d;
    const double s = 2.5 * scale / 1.1;
    d.similarity = {scale, 30, 200 * s, -33 * s};
    d.width = static_cast<int>(800 * s), d.height = static_cast<int>(730 * s);
    d.seed = 3;
    return Distort(plan, d);
  };
  const std::string plan_path = c.dir() + "/plan.png";
  WritePng(plan, plan_path);
  const proto::AlignOptions o = DefaultOptions();
  c.StartPipeline(1);
  for (const double scale : {1.1, 1 / 3.0}) {
    const std::string src_path = c.dir() + "/part_" + std::to_string(scale) + ".png";
    const MapImage src = part(scale);
    WritePng(src, src_path);
    const proto::AlignOptions job =
        PairOptions(o, DetailOf(src, o.interpreter()), DetailOf(plan, o.interpreter()));
    if (scale > 1) {
      EXPECT_EQ(job.interpreter().downsampling(), 2u);
      EXPECT_EQ(job.interpreter().destination_pooling(), 1u);
    } else {
      const uint32_t pool = job.interpreter().destination_pooling();
      EXPECT_GT(pool, 1u);
      EXPECT_GT(job.hypothesizer().max_scale() * pool, 3.0);  // in the maps' own pixels
    }
    const std::string want = Align(c, {src_path, plan_path});
    const Finished got = c.RunCli(Submit(c, {src_path, plan_path}));
    ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
    EXPECT_EQ(WithoutTimes(got.out), want) << "source scale " << scale;
  }
}

// A map file rewritten again and again (a robot's growing map): the interpreter withdraws the
// versions beyond the newest kVersionsPerMap, every node drops them, and a request for one of
// them again has it interpreted and sent again instead of waiting for a copy nobody holds.
TEST(Pipeline, AWithdrawnMapVersionAskedForAgainIsInterpretedAgain) {
  Cluster c(50, "withdrawn_version");
  std::vector<std::pair<std::string, std::string>> pairs;
  for (int k = 0; k <= static_cast<int>(wire::kVersionsPerMap); ++k) {
    pairs.push_back(WritePair(c.dir(), k));  // every k draws the same destination plan
  }
  const std::string robot = c.dir() + "/robot.png";
  const std::string dst = pairs[0].second;
  auto publish_version = [&](int k) {
    std::ifstream in(pairs[k].first, std::ios::binary);
    std::ofstream(robot, std::ios::binary) << in.rdbuf();
  };
  c.StartPipeline(1);
  std::vector<std::string> want;
  for (int k = 0; k < static_cast<int>(pairs.size()); ++k) {
    publish_version(k);
    want.push_back(Align(c, {robot, dst}));
    const Finished got = c.RunCli(Submit(c, {robot, dst}, 30));
    ASSERT_EQ(got.exit_code, 0) << "version " << k << ": " << got.err << c.Log("coordinator");
    EXPECT_EQ(WithoutTimes(got.out), want[k]) << "version " << k;
  }
  publish_version(0);  // withdrawn by now: the newest kVersionsPerMap are 1..kVersionsPerMap
  const Finished again = c.RunCli(Submit(c, {robot, dst}, 30));
  ASSERT_EQ(again.exit_code, 0) << again.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(again.out), want[0]);
  const std::string log = c.Log("interpreter");
  EXPECT_EQ(Count(log, "arrangement '" + robot + "'"), static_cast<int>(pairs.size()) + 1) << log;
  // Once per reading scale its pairs were read at (each robot version chooses its pair's).
  std::set<std::pair<uint32_t, uint32_t>> scales;
  const proto::InterpreterOptions o = DefaultOptions().interpreter();
  const MapDetail dst_detail = DetailOf(LoadMapFile(dst, DefaultOptions()).image, o);
  for (const auto& [src_path, dst_path] : pairs) {
    const ReadingScale scale =
        PairReading(DetailOf(LoadMapFile(src_path, DefaultOptions()).image, o), dst_detail, o);
    scales.insert({scale.up, scale.down});
  }
  EXPECT_EQ(Count(log, "arrangement '" + dst + "'"), static_cast<int>(scales.size())) << log;
}

// ROS map YAML and SVG inputs through the pipeline: the same JSON as align, metric included,
// and an SVG's drawn walls travel with its map.
TEST(Pipeline, RosYamlAndSvgMapsGiveTheSameResultAsAlign) {
  Cluster c(57, "formats");
  const auto pair = WritePair(c.dir(), 1);
  const std::string src_yaml = c.dir() + "/src.yaml", dst_yaml = c.dir() + "/dst.yaml";
  std::ofstream(src_yaml) << "image: " << pair.first << "\nresolution: 0.05\norigin: [1, 2, 0.3]\n";
  std::ofstream(dst_yaml) << "image: " << pair.second << "\nresolution: 0.04\norigin: [-4, 0, 0]\n";
  // The plan as a drawing: gray outside, each room a white rect with a black 6 px outline.
  const std::string svg = c.dir() + "/plan.svg";
  {
    std::ofstream f(svg);
    f << "<svg xmlns='http://www.w3.org/2000/svg' width='640' height='480'>"
      << "<rect width='640' height='480' fill='#7f7f7f'/>";
    for (const testing::Rect& r : testing::OfficePlan().rooms) {
      f << "<rect x='" << r.x0 << "' y='" << r.y0 << "' width='" << r.x1 - r.x0 << "' height='"
        << r.y1 - r.y0 << "' fill='white' stroke='black' stroke-width='6'/>";
    }
    f << "</svg>";
  }
  const Finished yaml_align = c.RunCli({"align", src_yaml, dst_yaml});
  ASSERT_EQ(yaml_align.exit_code, 0) << yaml_align.err;
  ASSERT_NE(yaml_align.out.find("\"metric\":{"), std::string::npos) << yaml_align.out;
  const Finished svg_align = c.RunCli({"align", pair.first, svg});
  c.StartPipeline(1);
  const Finished yaml_submit = c.RunCli(Submit(c, {src_yaml, dst_yaml}));
  ASSERT_EQ(yaml_submit.exit_code, 0) << yaml_submit.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(yaml_submit.out), WithoutTimes(yaml_align.out));
  const Finished svg_submit = c.RunCli(Submit(c, {pair.first, svg}));
  EXPECT_EQ(svg_submit.exit_code, svg_align.exit_code) << svg_submit.err;
  EXPECT_EQ(WithoutTimes(svg_submit.out), WithoutTimes(svg_align.out));
}

// A face with a hole (a hall around a block of rooms) crosses the wire whole: the pipeline
// gives the same result as align.
TEST(Pipeline, AFaceWithAHoleGivesTheSameResultAsAlign) {
  Cluster c(55, "holes");
  const MapImage plan = Draw(RingHallPlan());
  Distortion d;
  d.similarity = {0.9, 25, 200, 40};
  d.width = 1000;
  d.height = 900;
  d.noise_fraction = 0.002;
  const std::pair<std::string, std::string> pair{c.dir() + "/ring_src.png",
                                                 c.dir() + "/ring_dst.png"};
  WritePng(Distort(plan, d), pair.first);
  WritePng(plan, pair.second);
  const Finished interpreted = c.RunCli({"interpret", pair.second});
  ASSERT_EQ(interpreted.exit_code, 0) << interpreted.err;
  ASSERT_NE(interpreted.out.find("\"holes\":[[["), std::string::npos) << interpreted.out;
  const std::string want = Align(c, pair);
  c.StartPipeline(1);
  const Finished got = c.RunCli(Submit(c, pair));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
}

// With the walls' correlation on (configs/partial_maps.textproto), whose hypotheses read the
// source's open space, the hypothesizer node proposes what align does: the same JSON.
TEST(Pipeline, TheWallsCorrelationGivesTheSameResultAsAlign) {
  Cluster c(56, "correlation");
  const std::string config = c.dir() + "/partial.textproto";
  std::ofstream(config) << "hypothesizer { wall_correlation_hypotheses: 32 }\n";
  c.StartPipeline(1);
  for (int k : {1, 3}) {
    const auto pair = WritePair(c.dir(), k);
    const Finished want = c.RunCli({"align", pair.first, pair.second, "--config", config});
    ASSERT_NE(want.out.find("\"matrix\""), std::string::npos) << want.err << want.out;
    std::vector<std::string> submit = Submit(c, pair);
    submit.insert(submit.end(), {"--config", config});
    const Finished got = c.RunCli(submit);
    ASSERT_NE(got.out.find("\"matrix\""), std::string::npos) << got.err << c.Log("coordinator");
    EXPECT_EQ(WithoutTimes(got.out), WithoutTimes(want.out)) << "pair " << k;
  }
}

TEST(Pipeline, KilledScorerMidJobGivesTheIdenticalResult) {
  Cluster c(42, "kill_scorer");
  const auto pair = WritePair(c.dir(), 1);
  const std::string want = Align(c, pair);
  c.Start("mapalign-coordinator", {}, "coordinator");
  c.Start("mapalign-interpreter", {}, "interpreter");
  c.Start("mapalign-hypothesizer", {}, "hypothesizer");
  const pid_t victim = c.Start("mapalign-scorer", kSlowScorer, "scorer1");
  c.Start("mapalign-scorer", kSlowScorer, "scorer2");
  const pid_t submit = c.StartCli(Submit(c, pair), "submit");
  // Kill it once it has finished one batch and holds the next.
  ASSERT_TRUE(c.WaitForLog("scorer1", " scored in ", 1, 30)) << c.Log("coordinator");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // inside its next batch
  c.Kill(victim, SIGKILL);
  const Finished got = c.Wait(submit, 60);
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
  const std::string log = c.Log("coordinator");
  EXPECT_EQ(Count(log, "lost: reassigning 1 batches"), 1) << log;
  EXPECT_GE(Count(log, "reassigned to"), 1) << log;
}

TEST(Pipeline, ScorerKilledHoldingARefinementBatchGivesTheIdenticalResult) {
  Cluster c(49, "kill_refining_scorer");
  const auto pair = WritePair(c.dir(), 1);
  const std::string want = Align(c, pair);
  c.Start("mapalign-coordinator", {}, "coordinator");
  c.Start("mapalign-interpreter", {}, "interpreter");
  c.Start("mapalign-hypothesizer", {}, "hypothesizer");
  const pid_t victim = c.Start("mapalign-scorer", kSlowScorer, "scorer1");
  c.Start("mapalign-scorer", kSlowScorer, "scorer2");
  const pid_t submit = c.StartCli(Submit(c, pair), "submit");
  // The refinement round has begun: each scorer holds one candidate (capacity 1) for 250 ms.
  ASSERT_TRUE(c.WaitForLog("coordinator", "refinement: ", 1, 40)) << c.Log("coordinator");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  c.Kill(victim, SIGKILL);
  const Finished got = c.Wait(submit, 60);
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
  const std::string log = c.Log("coordinator");
  EXPECT_EQ(Count(log, "lost: reassigning 1 batches"), 1) << log;
  EXPECT_EQ(Count(log, "' round 3 batch "), 1) << log;  // the one reassigned
  EXPECT_EQ(Count(c.Log("scorer1"), " refined in "), 0) << c.Log("scorer1");
}

TEST(Pipeline, ScorerStartedAfterTheRequestTakesPart) {
  Cluster c(43, "late_scorer");
  const auto pair = WritePair(c.dir(), 2);
  const std::string want = Align(c, pair);
  c.StartPipeline(1, kSlowScorer);
  const pid_t submit = c.StartCli(Submit(c, pair), "submit");
  ASSERT_TRUE(c.WaitForLog("scorer1", " scored in ", 1, 30)) << c.Log("coordinator");
  c.Start("mapalign-scorer", kSlowScorer, "scorer2");
  const Finished got = c.Wait(submit, 60);
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
  EXPECT_GE(Count(c.Log("scorer2"), " scored in "), 1) << c.Log("coordinator");
  EXPECT_EQ(Count(c.Log("coordinator"), "scored by 2 scorers"), 1) << c.Log("coordinator");
}

TEST(Pipeline, TwentyConcurrentJobsEachGetExactlyOneResult) {
  Cluster c(44, "twenty_jobs");
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<std::string> want;
  for (int k = 0; k < 4; ++k) {
    pairs.push_back(WritePair(c.dir(), k));
    want.push_back(Align(c, pairs.back()));
  }
  c.StartPipeline(2);
  std::vector<pid_t> submits;
  for (int i = 0; i < 20; ++i) {
    submits.push_back(c.StartCli(Submit(c, pairs[i % 4], 60), "submit" + std::to_string(i)));
  }
  for (int i = 0; i < 20; ++i) {
    const Finished got = c.Wait(submits[i], 80);
    ASSERT_EQ(got.exit_code, 0) << "job " << i << ": " << got.err << c.Log("coordinator");
    EXPECT_EQ(WithoutTimes(got.out), want[i % 4]) << "job " << i;
  }
  const std::string log = c.Log("coordinator");
  EXPECT_EQ(Count(log, "' ok: score"), 20) << log;
  EXPECT_EQ(Count(log, "' from mapalign submit"), 20) << log;
}

// Writes one raw sample on `topic` once `readers` readers match.
template <class T>
void Inject(const wire::Participant& p, const dds_topic_descriptor_t* desc, const char* name,
            const T& sample, uint32_t readers) {
  wire::Topic topic(p, desc, name);
  wire::Writer writer(topic);
  ASSERT_TRUE(writer.WaitMatched(readers, 10000)) << name;
  writer.Write(&sample);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // delivered before the writer goes
}

TEST(Pipeline, MalformedSamplesAreDroppedAndTheProcessesKeepWorking) {
  Cluster c(45, "malformed");
  const auto pair = WritePair(c.dir(), 3);
  const std::string want = Align(c, pair);
  c.StartPipeline(1);
  for (const char* node : {"coordinator", "interpreter", "hypothesizer", "scorer1"}) {
    ASSERT_TRUE(c.WaitForLog(node, "ready on domain", 1, 20)) << node;
  }
  wire::Participant p(c.domain());
  char id[] = "bad", empty[] = "", text[] = "this is { not a config";
  uint8_t pixels[5] = {0};
  double nan = std::nan("");

  mapalign_wire_MapSample map{};  // 10x10 declared, 5 pixels sent
  map.map_id = id;
  map.width = map.height = 10;
  map.pixels._buffer = pixels;
  map.pixels._length = map.pixels._maximum = 5;
  Inject(p, &mapalign_wire_MapSample_desc, wire::kMapsTopic, map, 1);

  mapalign_wire_AlignmentRequest request{};  // config is not text-format options
  request.job_id = id;
  request.src_map_id = request.dst_map_id = id;
  request.config = text;
  request.client = empty;
  request.timeout_ms = 1000;
  Inject(p, &mapalign_wire_AlignmentRequest_desc, wire::kRequestsTopic, request, 3);

  mapalign_wire_Point2 two[2] = {{0, 0}, {nan, 1}};
  mapalign_wire_FaceWire face{};  // a 2-vertex polygon
  face.polygon._buffer = two;
  face.polygon._length = face.polygon._maximum = 2;
  mapalign_wire_ArrangementSample arrangement{};
  arrangement.map_id = id;
  arrangement.error = empty;
  arrangement.image_width = arrangement.image_height = 10;
  arrangement.faces._buffer = &face;
  arrangement.faces._length = arrangement.faces._maximum = 1;
  Inject(p, &mapalign_wire_ArrangementSample_desc, wire::kArrangementsTopic, arrangement, 3);

  uint32_t ids[2] = {1, 2};
  double matrices[3] = {1, 0, 0};
  mapalign_wire_HypothesisBatch batch{};  // 2 ids, 3 matrix numbers
  batch.job_id = batch.src_map_id = batch.dst_map_id = id;
  batch.scorer_id = batch.error = empty;
  batch.batch_count = 1;
  batch.ids._buffer = ids;
  batch.ids._length = batch.ids._maximum = 2;
  batch.matrices._buffer = matrices;
  batch.matrices._length = batch.matrices._maximum = 3;
  Inject(p, &mapalign_wire_HypothesisBatch_desc, wire::kHypothesesTopic, batch, 1);
  batch.round = 7;  // no such round
  Inject(p, &mapalign_wire_HypothesisBatch_desc, wire::kWorkTopic, batch, 1);

  double one_score[1] = {nan};
  mapalign_wire_ScoreBatch scores{};  // 2 ids, 1 score
  scores.job_id = scores.scorer_id = id;
  scores.round = 1;
  scores.ids._buffer = ids;
  scores.ids._length = scores.ids._maximum = 2;
  scores.scores._buffer = one_score;
  scores.scores._length = scores.scores._maximum = 1;
  Inject(p, &mapalign_wire_ScoreBatch_desc, wire::kScoresTopic, scores, 1);

  mapalign_wire_ScorerStatus status{};  // capacity 0
  status.scorer_id = id;
  status.host = empty;
  Inject(p, &mapalign_wire_ScorerStatus_desc, wire::kScorersTopic, status, 1);

  mapalign_wire_AlignmentResultSample result{};  // no such status
  result.job_id = id;
  result.status = text;
  result.error = result.reason = empty;
  Inject(p, &mapalign_wire_AlignmentResultSample_desc, wire::kResultsTopic, result, 1);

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
  // Still working, with the same result as ever.
  const Finished got = c.RunCli(Submit(c, pair));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
}

TEST(Pipeline, RequestForAMapThatNeverArrivesTimesOutAloneWithAClearError) {
  Cluster c(46, "missing_map");
  const auto pair = WritePair(c.dir(), 4);
  const std::string want = Align(c, pair);
  c.StartPipeline(1);
  wire::Participant p(c.domain());
  wire::Topic requests_topic(p, &mapalign_wire_AlignmentRequest_desc, wire::kRequestsTopic);
  wire::Topic results_topic(p, &mapalign_wire_AlignmentResultSample_desc, wire::kResultsTopic);
  wire::Reader results(results_topic);
  wire::Writer requests(requests_topic);
  ASSERT_TRUE(requests.WaitMatched(3, 20000));
  wire::Request r;
  r.job_id = "orphan";
  r.src_map_id = "never-published.png";
  r.dst_map_id = "never-published-either.png";
  r.config = wire::OptionsToText(DefaultOptions());
  r.timeout_ms = 2000;
  wire::RequestOut out(r);
  requests.Write(out.sample());

  // Meanwhile a good job completes as usual.
  const Finished got = c.RunCli(Submit(c, pair));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);

  wire::Result result;
  bool found = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!found && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    results.TakeEach<mapalign_wire_AlignmentResultSample>([&](const auto& s, const auto& info) {
      std::string why;
      if (info.valid_data && std::string(s.job_id) == "orphan") {
        found = wire::FromWire(s, wire::Limits(), &result, &why);
      }
    });
  }
  ASSERT_TRUE(found) << c.Log("coordinator");
  EXPECT_EQ(result.status, "timeout");
  EXPECT_NE(result.error.find("'never-published.png'"), std::string::npos) << result.error;
  EXPECT_NE(result.error.find("never arrived"), std::string::npos) << result.error;
}

TEST(Pipeline, BuiltinPublicationTopicListsEveryPipelineTopicWithItsType) {
  Cluster c(47, "builtin_topics");
  const auto pair = WritePair(c.dir(), 5);
  c.StartPipeline(1, kSlowScorer);
  const pid_t submit = c.StartCli(Submit(c, pair), "submit");  // its writers: maps, requests

  wire::Participant p(c.domain());
  const dds_entity_t reader =
      dds_create_reader(p.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  ASSERT_GT(reader, 0);
  const std::map<std::string, std::string> want{
      {wire::kMapsTopic, "mapalign::wire::MapSample"},
      {wire::kArrangementsTopic, "mapalign::wire::ArrangementSample"},
      {wire::kRequestsTopic, "mapalign::wire::AlignmentRequest"},
      {wire::kHypothesesTopic, "mapalign::wire::HypothesisBatch"},
      {wire::kWorkTopic, "mapalign::wire::HypothesisBatch"},
      {wire::kScoresTopic, "mapalign::wire::ScoreBatch"},
      {wire::kResultsTopic, "mapalign::wire::AlignmentResultSample"},
      {wire::kScorersTopic, "mapalign::wire::ScorerStatus"}};
  std::map<std::string, std::string> seen;
  std::set<std::string> with_type_info;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (with_type_info.size() < want.size() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    void* samples[64] = {nullptr};
    dds_sample_info_t infos[64];
    const int n = dds_take(reader, samples, infos, 64, 64);
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      auto* e = static_cast<dds_builtintopic_endpoint_t*>(samples[i]);
      const std::string topic = e->topic_name;
      if (want.count(topic) == 0) continue;
      seen[topic] = e->type_name;
      const dds_typeinfo_t* info = nullptr;
      if (dds_builtintopic_get_endpoint_type_info(e, &info) == DDS_RETCODE_OK && info != nullptr) {
        with_type_info.insert(topic);
      }
    }
    if (n > 0) dds_return_loan(reader, samples, n);
  }
  for (const auto& [topic, type] : want) {
    EXPECT_EQ(seen[topic], type) << topic;
    EXPECT_EQ(with_type_info.count(topic), 1u) << topic << " has no type information";
  }
  EXPECT_EQ(c.Wait(submit, 60).exit_code, 0) << c.Log("coordinator");
}

TEST(Pipeline, LaunchRunsThePipelineAndStopsItAllOnSigterm) {
  Cluster c(48, "launch");
  const auto pair = WritePair(c.dir(), 0);
  const std::string want = Align(c, pair);
  const pid_t launch = c.Start(
      "mapalign", {"launch", "--domain", std::to_string(c.domain()), "--scorers", "2"}, "launch");
  const Finished got = c.RunCli(Submit(c, pair));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("launch");
  EXPECT_EQ(WithoutTimes(got.out), want);
  c.Kill(launch, SIGTERM);
  const Finished stopped = c.Wait(launch, 15);
  EXPECT_EQ(stopped.exit_code, 0) << stopped.err;
  const std::string log = c.Log("launch");
  EXPECT_EQ(Count(log, "started "), 5) << log;
  EXPECT_EQ(Count(log, "]: stopping"), 6) << log;  // each of the 5 nodes cleanly, and launch
  // Every child is gone (launch reaped them).
  for (size_t at = log.find("(pid "); at != std::string::npos; at = log.find("(pid ", at + 1)) {
    const pid_t pid = std::stoi(log.substr(at + 5));
    EXPECT_NE(kill(pid, 0), 0) << "child " << pid << " still running";
  }
}

}  // namespace
}  // namespace mapalign::testing
