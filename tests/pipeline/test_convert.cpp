// The wire conversion layer on its own (no DDS traffic): what goes out comes back bit for bit,
// and every kind of bad sample is refused with a reason naming it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "floor_plan.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/dds_node.h"

namespace mapalign::wire {
namespace {

Arrangement SomeArrangement() {
  Arrangement a;
  a.image_width = 640;
  a.image_height = 480;
  a.orientations_deg = {12.5, 102.5};
  a.lines = {{{0.1, 0.2}, {300.3, 0.2}}};
  a.walls = {{{1, 2}, {3, 4}}, {{5, 6}, {7, 8}}};
  a.wall_points = {{1.0 / 3, 2.0 / 3}, {5, 6}};
  a.free_points = {{20.25, 30.5}, {0.1, 479.9}, {639.5, 2.0 / 3}};
  Face f;
  f.polygon = {{0, 0}, {10, 0}, {10, 10}, {0, 10.000000000000002}};
  f.area = 100;
  f.occupancy = 0.125;
  f.ombb = {Point{0, 0}, Point{10, 0}, Point{10, 10}, Point{0, 10}};
  f.center = {5, 5};
  f.area_weight = 0.7;
  f.neighbors = {1};
  Face g = f;
  g.neighbors = {0};
  g.area_weight = 0.3;
  g.open_sides = 0b1010;
  g.holes = {{{2, 2}, {4, 2}, {4, 4}, {2, 4.000000000000001}}, {{6, 6}, {8, 6}, {8, 8}}};
  a.faces = {f, g};
  return a;
}

bool Same(const Point& a, const Point& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(WireConvert, ArrangementRoundTripIsBitExact) {
  const Arrangement a = SomeArrangement();
  const ArrangementKey key{"map.png", 42, 7};
  ArrangementOut out(key, a, 12.5);
  ArrangementIn in;
  std::string why;
  ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
  EXPECT_TRUE(in.key == key);
  EXPECT_TRUE(in.error.empty());
  const Arrangement& b = in.arrangement;
  ASSERT_EQ(b.faces.size(), a.faces.size());
  EXPECT_EQ(b.orientations_deg, a.orientations_deg);
  for (size_t i = 0; i < a.faces.size(); ++i) {
    ASSERT_EQ(b.faces[i].polygon.size(), a.faces[i].polygon.size());
    for (size_t k = 0; k < a.faces[i].polygon.size(); ++k) {
      EXPECT_TRUE(Same(b.faces[i].polygon[k], a.faces[i].polygon[k]));
    }
    ASSERT_EQ(b.faces[i].holes.size(), a.faces[i].holes.size());
    for (size_t h = 0; h < a.faces[i].holes.size(); ++h) {
      ASSERT_EQ(b.faces[i].holes[h].size(), a.faces[i].holes[h].size());
      for (size_t k = 0; k < a.faces[i].holes[h].size(); ++k) {
        EXPECT_TRUE(Same(b.faces[i].holes[h][k], a.faces[i].holes[h][k]));
      }
    }
    EXPECT_EQ(b.faces[i].neighbors, a.faces[i].neighbors);
    EXPECT_EQ(b.faces[i].area_weight, a.faces[i].area_weight);
    EXPECT_EQ(b.faces[i].open_sides, a.faces[i].open_sides);
  }
  EXPECT_TRUE(Same(b.wall_points[0], a.wall_points[0]));
  ASSERT_EQ(b.free_points.size(), a.free_points.size());
  for (size_t i = 0; i < a.free_points.size(); ++i) {
    EXPECT_TRUE(Same(b.free_points[i], a.free_points[i]));
  }
}

// Wall points travel as exact fractions when every one is one (the interpreter's are means of
// a few pixels), else all as doubles; both ways bit for bit and in order.
TEST(WireConvert, WallPointsTravelAsExactFractionsOrAllAsDoubles) {
  Arrangement a = SomeArrangement();
  a.wall_points = {{1.0 / 3, 2.0 / 3}, {1597.0 / 16, 11.0 / 7}, {0.1, -3}, {5, 6}};
  // Means of many pixels, as the interpreter's free points are (x * n rounds off the sum).
  for (int sum = 100000; sum < 100400; sum += 7)
    a.wall_points.push_back({sum / 61.0, (sum + 13) / 61.0});
  for (const bool fractions : {true, false}) {
    if (!fractions) a.wall_points.push_back({M_PI, 2});
    ArrangementOut out({"m", 1, 2}, a, 0);
    const auto& s = *out.sample();
    EXPECT_EQ(s.wall_points.count, fractions ? a.wall_points.size() : 0u);
    EXPECT_EQ(s.wall_points.points._length, fractions ? 0u : a.wall_points.size());
    ArrangementIn in;
    std::string why;
    ASSERT_TRUE(FromWire(s, Limits(), &in, &why)) << why;
    ASSERT_EQ(in.arrangement.wall_points.size(), a.wall_points.size());
    for (size_t i = 0; i < a.wall_points.size(); ++i) {
      EXPECT_TRUE(Same(in.arrangement.wall_points[i], a.wall_points[i])) << i;
    }
  }
}

TEST(WireConvert, RefusesMalformedWallPointFractions) {
  Arrangement a = SomeArrangement();
  ArrangementOut out({"m", 1, 2}, a, 0);
  mapalign_wire_ArrangementSample s = *out.sample();
  ASSERT_EQ(s.wall_points.count, 2u);
  ArrangementIn in;
  std::string why;
  s.wall_points.count = 3;  // more than the records hold
  EXPECT_FALSE(FromWire(s, Limits(), &in, &why));
  EXPECT_NE(why.find("not 3 of 9 bytes"), std::string::npos) << why;
  s = *out.sample();
  uint8_t garbage[4] = {1, 2, 3, 4};
  s.wall_points.deflated._buffer = garbage;
  s.wall_points.deflated._length = 4;
  EXPECT_FALSE(FromWire(s, Limits(), &in, &why));
  EXPECT_NE(why.find("corrupt"), std::string::npos) << why;
  s = *out.sample();
  mapalign_wire_Point2 extra{1, 1};
  s.wall_points.points._buffer = &extra;
  s.wall_points.points._length = 1;
  EXPECT_FALSE(FromWire(s, Limits(), &in, &why));
  EXPECT_NE(why.find("both"), std::string::npos) << why;
}

TEST(WireConvert, OptionsTextRoundTripRestoresEveryField) {
  proto::AlignOptions o = DefaultOptions();
  o.mutable_selection()->set_dbscan_eps(0.1 + 0.2);  // not exactly representable in decimal
  proto::AlignOptions back;
  std::string why;
  ASSERT_TRUE(OptionsFromText(OptionsToText(o), &back, &why)) << why;
  EXPECT_EQ(back.SerializeAsString(), o.SerializeAsString());
  EXPECT_EQ(InterpreterConfigVersion(back.interpreter()),
            InterpreterConfigVersion(o.interpreter()));
}

TEST(WireConvert, RefusesBadSamplesWithAReason) {
  std::string why;
  Arrangement a = SomeArrangement();
  a.faces[0].neighbors = {5};  // out of range
  {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("neighbor index out of range"), std::string::npos) << why;
  }
  a = SomeArrangement();
  a.faces[1].polygon[2].x = std::nan("");
  {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("face 1: vertex not finite"), std::string::npos) << why;
  }
  a = SomeArrangement();
  a.faces[1].holes[1][0].y = std::numeric_limits<double>::infinity();
  {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("face 1 hole 1: vertex not finite"), std::string::npos) << why;
  }
  a = SomeArrangement();
  a.faces[1].holes[0].resize(2);
  {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("face 1 hole 0: outline has 2 vertices"), std::string::npos) << why;
  }
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  {
    MapOut out("m", ContentVersion(map) + 1, map);  // version does not match the pixels
    MapImage in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("version"), std::string::npos) << why;
    Limits small;
    small.max_pixels = 100;
    MapOut good("m", ContentVersion(map), map);
    EXPECT_FALSE(FromWire(*good.sample(), small, &in, &why));
    EXPECT_NE(why.find("exceed the limit"), std::string::npos) << why;
    EXPECT_TRUE(FromWire(*good.sample(), Limits(), &in, &why)) << why;
    EXPECT_EQ(in.pixels, map.pixels);
  }
  Batch b;
  b.job_id = "j";
  b.round = 1;
  b.src_map_id = b.dst_map_id = "m";
  b.hypotheses.resize(2);
  b.hypotheses[0].id = 4;
  b.hypotheses[1].id = 3;  // not ascending
  {
    BatchOut out(b);
    Batch in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("ids not ascending"), std::string::npos) << why;
  }
  // Round 0 carries face indices: a face pair's, or -1 on both sides (a wall-profile fit).
  b.round = 0;
  b.hypotheses[1].id = 5;
  b.hypotheses[0].src_face = b.hypotheses[0].dst_face = 0;
  b.hypotheses[1].src_face = b.hypotheses[1].dst_face = -1;
  {
    BatchOut out(b);
    Batch in;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
    EXPECT_EQ(in.hypotheses[1].src_face, -1);
    EXPECT_EQ(in.hypotheses[1].dst_face, -1);
  }
  b.hypotheses[1].dst_face = 2;  // half a face pair
  {
    BatchOut out(b);
    Batch in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("bad face index"), std::string::npos) << why;
  }
  Request r;
  r.job_id = "j";
  r.src_map_id = r.dst_map_id = "m";
  r.timeout_ms = 0;  // no timeout: refused
  {
    RequestOut out(r);
    Request in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("timeout_ms"), std::string::npos) << why;
  }
  proto::AlignOptions o;
  EXPECT_FALSE(OptionsFromText("selection { no_such_field: 1 }", &o, &why));
}

// Values that are finite but that the stage code cannot take (issue 8: a negative weight made
// every scorer's ScoringContext throw; a wall point at 1e12 made the refinement grid's
// allocation throw) are refused where the sample is read.
TEST(WireConvert, RefusesFiniteValuesTheStagesCannotTake) {
  auto refused = [](const Arrangement& a, const std::string& reason) {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    std::string why;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why)) << reason;
    EXPECT_NE(why.find(reason), std::string::npos) << why;
  };
  Arrangement a = SomeArrangement();
  a.faces[0].area_weight = -0.5;
  refused(a, "face 0: area_weight -0.5");
  a = SomeArrangement();
  a.faces[1].area_weight = 7;
  refused(a, "face 1: area_weight 7");
  a = SomeArrangement();
  a.faces[0].occupancy = -1;
  refused(a, "face 0: occupancy");
  a = SomeArrangement();
  a.faces[0].area = 1e30;
  refused(a, "face 0: area");
  a = SomeArrangement();
  a.wall_points[1] = {1e12, 3};
  refused(a, "wall point not finite or beyond 4x the image size");
  a = SomeArrangement();
  a.free_points[2] = {std::nan(""), 3};
  refused(a, "free point not finite or beyond 4x the image size");
  a = SomeArrangement();
  a.faces[1].polygon[0] = {-1e9, 0};
  refused(a, "face 1: vertex not finite or beyond");
  a = SomeArrangement();
  a.faces[0].center = {5, 1e8};
  refused(a, "face 0: center");
  a = SomeArrangement();
  a.faces[0].ombb[2] = {1e7, 0};
  refused(a, "face 0: ombb corner");
  a = SomeArrangement();
  a.faces[1].open_sides = 16;
  refused(a, "face 1: open_sides 16");
  a = SomeArrangement();
  a.walls[0].b = {3, -1e10};
  refused(a, "wall not finite or beyond");
  a = SomeArrangement();
  a.orientations_deg[0] = 1e300;
  refused(a, "orientation");
  // At the edge of the reach: still taken.
  a = SomeArrangement();
  a.wall_points[1] = {-2560, 4 * 640};
  {
    ArrangementOut out({"m", 1, 1}, a, 1);
    ArrangementIn in;
    std::string why;
    EXPECT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
  }

  Batch b;
  b.job_id = "j";
  b.round = 1;
  b.src_map_id = b.dst_map_id = "m";
  b.hypotheses.resize(1);
  b.hypotheses[0].transform.m = {1, 0, 1e300, 0, 1, 0};
  {
    BatchOut out(b);
    Batch in;
    std::string why;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("not finite or huge"), std::string::npos) << why;
  }
  b.hypotheses[0].transform.m = {1e5, 0, 0, 0, 1, 0};
  {
    BatchOut out(b);
    Batch in;
    std::string why;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
  }
}

TEST(WireConvert, ScorerFailuresAndResultIdentityTravel) {
  Scores sc;
  sc.job_id = "j";
  sc.round = 2;
  sc.batch_index = 3;
  sc.scorer_id = "s";
  sc.attempt = 1;
  sc.incarnation = 0xfedcba9876543210ull;
  sc.error = "scoring context: boom";
  {
    ScoresOut out(sc);
    Scores in;
    std::string why;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
    EXPECT_EQ(in.error, sc.error);
    EXPECT_EQ(in.incarnation, sc.incarnation);
    EXPECT_TRUE(in.scores.empty());
  }
  Batch b;
  b.job_id = "j";
  b.round = 1;
  b.src_map_id = b.dst_map_id = "m";
  b.incarnation = 77;
  {
    BatchOut out(b);
    Batch in;
    std::string why;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
    EXPECT_EQ(in.incarnation, 77u);
  }
  Result r;
  r.job_id = "j";
  r.status = "ok";
  r.client = "mapalign submit h:1:ab";
  r.src_map_id = "a.png";
  r.src_version = 0xffffffffffffffffull;
  r.dst_map_id = "b.png";
  r.dst_version = 5;
  {
    ResultOut out(r);
    Result in;
    std::string why;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
    EXPECT_EQ(in.client, r.client);
    EXPECT_EQ(in.src_map_id, r.src_map_id);
    EXPECT_EQ(in.src_version, r.src_version);
    EXPECT_EQ(in.dst_map_id, r.dst_map_id);
    EXPECT_EQ(in.dst_version, r.dst_version);
  }
}

TEST(WireConvert, ResultsCarryConfidenceAndTheEstimateOfALowConfidenceAnswer) {
  Result r;
  r.job_id = "j";
  r.status = "no_alignment";
  r.result.reason = "low_confidence: 0.2 below the threshold 0.5";
  r.result.has_estimate = true;
  r.result.confidence = 0.2;
  r.result.transform.m = {0.5, -0.25, 3, 0.25, 0.5, 4};
  std::string why;
  {
    ResultOut out(r);
    Result in;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
    EXPECT_TRUE(in.result.has_estimate);
    EXPECT_EQ(in.result.confidence, 0.2);
    EXPECT_EQ(in.result.transform.m, r.result.transform.m);
  }
  r.result.confidence = 1.5;
  {
    ResultOut out(r);
    Result in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("confidence"), std::string::npos) << why;
  }
}

TEST(WireConvert, RefinementBatchAndRefinedCandidatesRoundTripBitExact) {
  Batch b;
  b.job_id = "j";
  b.round = kRefineRound;
  b.src_map_id = b.dst_map_id = "m";
  b.hypotheses.resize(1);
  b.hypotheses[0].id = 17;
  b.hypotheses[0].transform.m = {0.1, 0.2, 1.0 / 3, -0.2, 0.1, 7.25};
  b.start_scores = {0.1 + 0.2};
  b.options = RefinementToText(DefaultOptions().refinement());
  b.slot = 41;
  BatchOut out(b);
  Batch in;
  std::string why;
  ASSERT_TRUE(FromWire(*out.sample(), Limits(), &in, &why)) << why;
  EXPECT_EQ(in.slot, 41u);
  EXPECT_EQ(in.round, kRefineRound);
  EXPECT_EQ(in.hypotheses[0].transform.m, b.hypotheses[0].transform.m);
  EXPECT_EQ(in.start_scores, b.start_scores);
  EXPECT_EQ(in.options, b.options);

  Scores sc;
  sc.job_id = "j";
  sc.round = kRefineRound;
  sc.scorer_id = "s";
  RefinedCandidate r;
  r.hypothesis_id = 17;
  r.transform.m = {1.0 / 7, 0, 3, 0, 1.0 / 7, -4};
  r.score = 0.7;
  r.quality = 0.1 + 0.7;
  r.conflict = 1.0 / 3;
  sc.refined = {r};
  ScoresOut sout(sc);
  Scores back;
  ASSERT_TRUE(FromWire(*sout.sample(), Limits(), &back, &why)) << why;
  ASSERT_EQ(back.refined.size(), 1u);
  EXPECT_TRUE(back.scores.empty());
  EXPECT_EQ(back.refined[0].hypothesis_id, 17u);
  EXPECT_EQ(back.refined[0].transform.m, r.transform.m);
  EXPECT_EQ(back.refined[0].score, r.score);
  EXPECT_EQ(back.refined[0].quality, r.quality);
  EXPECT_EQ(back.refined[0].conflict, r.conflict);
}

TEST(WireConvert, RefusesBadRefinementSamplesWithAReason) {
  std::string why;
  Batch b;
  b.job_id = "j";
  b.round = kRefineRound;
  b.src_map_id = b.dst_map_id = "m";
  b.hypotheses.resize(1);
  b.options = RefinementToText(DefaultOptions().refinement());
  {
    BatchOut out(b);  // no start score for the candidate
    Batch in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("start scores"), std::string::npos) << why;
  }
  b.start_scores = {0.5};
  b.options.clear();
  {
    BatchOut out(b);
    Batch in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("without options"), std::string::npos) << why;
  }
  Scores sc;
  sc.job_id = "j";
  sc.round = kRefineRound;
  sc.scorer_id = "s";
  RefinedCandidate r;
  r.quality = std::nan("");
  sc.refined = {r};
  {
    ScoresOut out(sc);
    Scores in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  }
  sc.refined[0].quality = 0.5;
  sc.refined[0].conflict = 1.5;  // a fraction beyond 1 would win every near-tie
  {
    ScoresOut out(sc);
    Scores in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("refined candidate 0"), std::string::npos) << why;
  }
  // Plain scores claiming round 3 come without matrices or qualities.
  sc.refined.clear();
  sc.scores = {{1, 0.5}};
  {
    ScoresOut out(sc);
    Scores in;
    EXPECT_FALSE(FromWire(*out.sample(), Limits(), &in, &why));
    EXPECT_NE(why.find("refined candidates"), std::string::npos) << why;
  }
}

TEST(WireConvert, DrawnWallsTravelWithTheMapAndChangeItsVersion) {
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  const uint64_t raster_version = ContentVersion(map);
  map.drawn_walls = {{{10.5, 20}, {300, 20}}, {{10.5, 20}, {10.5, 200}}};
  EXPECT_NE(ContentVersion(map), raster_version);
  MapOut out("plan.svg", ContentVersion(map), map);
  MapImage back;
  std::string why;
  ASSERT_TRUE(FromWire(*out.sample(), Limits{}, &back, &why)) << why;
  ASSERT_EQ(back.drawn_walls.size(), 2u);
  EXPECT_EQ(back.drawn_walls[1].b.y, 200);
  MapImage far = map;
  far.drawn_walls[0].b.x = 1e12;
  MapOut bad("far.svg", ContentVersion(far), far);
  EXPECT_FALSE(FromWire(*bad.sample(), Limits{}, &back, &why));
  EXPECT_NE(why.find("drawn wall 0"), std::string::npos) << why;
}

TEST(WireConvert, OccupancyGridRoundTripsWithItsFrame) {
  OccupancyGrid grid;
  grid.width = 4;
  grid.height = 3;
  grid.frame.resolution = 0.05f;  // float on the ROS 2 wire
  grid.frame.origin_x = -12.5;
  grid.frame.origin_y = 3.25;
  grid.frame.origin_yaw = 0.75;
  grid.frame.frame_id = "robot1/map";
  grid.cells = {-1, 0, 100, 50, 0, 0, 0, 0, 100, 100, -1, -1};
  OccupancyGridOut out(grid, {17, 500});
  OccupancyGrid back;
  RosTime stamp;
  std::string why;
  ASSERT_TRUE(FromWire(*out.sample(), Limits{}, &back, &stamp, &why)) << why;
  EXPECT_EQ(back.cells, grid.cells);
  EXPECT_EQ(back.width, 4u);
  EXPECT_EQ(back.frame.frame_id, "robot1/map");
  EXPECT_DOUBLE_EQ(back.frame.origin_x, -12.5);
  EXPECT_NEAR(back.frame.origin_yaw, 0.75, 1e-12);
  EXPECT_FLOAT_EQ(static_cast<float>(back.frame.resolution), 0.05f);
  EXPECT_EQ(stamp.sec, 17);
  EXPECT_EQ(stamp.nanosec, 500u);
}

TEST(WireConvert, BadOccupancyGridsAreRefusedWithAReason) {
  OccupancyGrid grid;
  grid.width = 2;
  grid.height = 2;
  grid.frame.resolution = 0.1;
  grid.cells = {0, 0, 0, 0};
  auto refused = [](const nav_msgs_msg_dds__OccupancyGrid_& s) {
    OccupancyGrid g;
    RosTime t;
    std::string why;
    EXPECT_FALSE(FromWire(s, Limits{}, &g, &t, &why));
    return why;
  };
  {
    OccupancyGridOut out(grid, {});
    nav_msgs_msg_dds__OccupancyGrid_ s = *out.sample();
    s.data._length = 3;
    EXPECT_NE(refused(s).find("width*height"), std::string::npos);
    s = *out.sample();
    s.info.resolution = -1;
    EXPECT_NE(refused(s).find("resolution"), std::string::npos);
    s = *out.sample();
    s.info.origin.orientation = {0.7, 0, 0, 0.7};  // a roll: not a planar map
    EXPECT_NE(refused(s).find("turn about z"), std::string::npos);
    s = *out.sample();
    s.info.origin.position.x = std::nan("");
    EXPECT_NE(refused(s).find("origin"), std::string::npos);
  }
  grid.cells[3] = 101;
  OccupancyGridOut out(grid, {});
  EXPECT_NE(refused(*out.sample()).find("outside -1..100"), std::string::npos);
}

TEST(WireConvert, RefinementOptionsRoundTripAndAreValidated) {
  proto::RefinementOptions o = DefaultOptions().refinement();
  o.set_gate_px(o.gate_px() + 1.0 / 3);
  const std::string text = RefinementToText(o);
  EXPECT_LT(text.size(), OptionsToText(DefaultOptions()).size() / 4);
  proto::RefinementOptions back;
  std::string why;
  ASSERT_TRUE(RefinementFromText(text, &back, &why)) << why;
  EXPECT_EQ(back.gate_px(), o.gate_px());
  EXPECT_EQ(RefinementToText(back), text);
  EXPECT_FALSE(RefinementFromText("gate_px: -1", &back, &why));
  EXPECT_EQ(why.rfind("refinement options", 0), 0u) << why;
  EXPECT_FALSE(RefinementFromText("refinement { gate_px: 2 }", &back, &why));
  EXPECT_NE(why.find("not text-format RefinementOptions"), std::string::npos) << why;
}

TEST(WireConvert, ArrangementCacheKeepsWhatIsUsed) {
  ArrangementCache cache(2);
  auto entry = [](const std::string& id) {
    auto in = std::make_shared<ArrangementIn>();
    in->key = {id, 1, 2};
    return in;
  };
  cache.Add(entry("reference"));
  cache.Add(entry("robot@1"));
  ASSERT_NE(cache.Find({"reference", 1, 2}), nullptr);  // used: now the most recent
  cache.Add(entry("robot@2"));                          // evicts robot@1, not the reference
  EXPECT_NE(cache.Find({"reference", 1, 2}), nullptr);
  EXPECT_EQ(cache.Find({"robot@1", 1, 2}), nullptr);
  EXPECT_NE(cache.Find({"robot@2", 1, 2}), nullptr);
}

TEST(WireConvert, ArrangementCacheDropsWhatItsWriterWithdrew) {
  ArrangementCache cache(8);
  auto in = std::make_shared<ArrangementIn>();
  in->key = {"robot", 7, 2};
  cache.Add(in);
  std::shared_ptr<const ArrangementIn> held = cache.Find({"robot", 7, 2});
  ASSERT_NE(held, nullptr);
  cache.Erase({"robot", 7, 2});
  cache.Erase({"robot", 8, 2});  // never held: nothing happens
  EXPECT_EQ(cache.Find({"robot", 7, 2}), nullptr);
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_EQ(held->key.version, 7u);  // work in progress keeps its copy
}

TEST(WireConvert, NewestPerMapPushesOutAMapsOldestVersionOnly) {
  NewestPerMap newest(2);
  EXPECT_FALSE(newest.Note({"robot", 1, 0}));
  EXPECT_FALSE(newest.Note({"reference", 1, 0}));
  EXPECT_FALSE(newest.Note({"robot", 2, 0}));
  EXPECT_FALSE(newest.Note({"robot", 1, 0}));  // noted again: now the newest, nothing out
  const std::optional<ArrangementKey> out = newest.Note({"robot", 3, 0});
  ASSERT_TRUE(out);
  EXPECT_EQ(*out, (ArrangementKey{"robot", 2, 0}));
  // Another map's versions never push out the reference.
  for (uint64_t v = 4; v < 20; ++v) {
    const std::optional<ArrangementKey> o = newest.Note({"robot", v, 0});
    ASSERT_TRUE(o);
    EXPECT_EQ(o->map_id, "robot");
  }
  // A key forgotten (fallen out elsewhere) frees its place.
  newest.Forget({"robot", 19, 0});
  EXPECT_FALSE(newest.Note({"robot", 20, 0}));
  EXPECT_TRUE(newest.Note({"robot", 21, 0}));
}

// Results: only a failed job has an error kind, only selection's answer a matrix.
TEST(WireConvert, ResultsCarryAnErrorKindOnlyWhenFailedAndAMatrixOnlyWhenAnswered) {
  Result ok;
  ok.job_id = "j";
  ok.status = "ok";
  ok.result.aligned = true;
  ok.result.transform.m = {1.5, 0.25, 10, -0.25, 1.5, 20};
  ResultOut ok_out(ok);
  EXPECT_EQ(ok_out.sample()->error_kind, mapalign_wire_ERROR_KIND_NONE);
  ASSERT_EQ(ok_out.sample()->matrix._length, 6u);
  Result back;
  std::string why;
  ASSERT_TRUE(FromWire(*ok_out.sample(), Limits(), &back, &why)) << why;
  EXPECT_EQ(back.result.transform.m, ok.result.transform.m);

  for (const char* status : {"error", "timeout"}) {
    Result failed;
    failed.job_id = "j";
    failed.status = status;
    failed.error = "it went wrong";
    failed.error_kind = Error::Kind::kInput;
    ResultOut out(failed);
    EXPECT_EQ(out.sample()->matrix._length, 0u) << status << ": no matrix, not an identity";
    EXPECT_EQ(out.sample()->error_kind, mapalign_wire_ERROR_KIND_INPUT) << status;
    ASSERT_TRUE(FromWire(*out.sample(), Limits(), &back, &why)) << why;
    EXPECT_EQ(back.error_kind, Error::Kind::kInput);
  }

  // Inconsistent samples are refused: an error with no kind, an ok result with one or with no
  // matrix, an error with a matrix.
  mapalign_wire_AlignmentResultSample bad = *ok_out.sample();
  bad.error_kind = mapalign_wire_ERROR_KIND_INTERNAL;
  EXPECT_FALSE(FromWire(bad, Limits(), &back, &why));
  EXPECT_NE(why.find("error_kind"), std::string::npos) << why;
  bad = *ok_out.sample();
  bad.matrix._length = 0;
  EXPECT_FALSE(FromWire(bad, Limits(), &back, &why));
  char error[] = "error";
  bad = *ok_out.sample();
  bad.status = error;
  bad.aligned = false;
  bad.error_kind = mapalign_wire_ERROR_KIND_INTERNAL;
  EXPECT_FALSE(FromWire(bad, Limits(), &back, &why));
  EXPECT_NE(why.find("matrix"), std::string::npos) << why;
  bad.matrix._length = 0;
  bad.error_kind = mapalign_wire_ERROR_KIND_NONE;
  EXPECT_FALSE(FromWire(bad, Limits(), &back, &why));
}

TEST(WireConvert, AnEmptyConfigIsTheDefaultsAndErrorsSayRequestConfigOnce) {
  proto::AlignOptions options;
  std::string why;
  for (const char* empty : {"", "  \n\t"}) {
    ASSERT_TRUE(OptionsFromText(empty, &options, &why)) << why;
    EXPECT_EQ(OptionsToText(options), OptionsToText(DefaultOptions()));
  }
  EXPECT_FALSE(OptionsFromText("no_such_field: 1", &options, &why));
  EXPECT_EQ(why.rfind("request config: ", 0), 0u) << why;
  EXPECT_EQ(why.find("request config", 1), std::string::npos) << why;
  EXPECT_NE(why.find("1:"), std::string::npos) << "names the line: " << why;
  EXPECT_FALSE(OptionsFromText("interpreter { max_pixels: 0 }", &options, &why));
  EXPECT_EQ(why.rfind("request config: ", 0), 0u) << why;
  EXPECT_EQ(why.find("request config", 1), std::string::npos) << why;
}

// Issue 11: a request's options are network input. A gate that would ask for a grid of 1e23
// cells or an angle histogram of 4e9 bins is refused where the config is read, naming the field.
TEST(WireConvert, ARequestConfigOutOfBoundsIsRefusedNamingTheField) {
  struct Case {
    const char* field;
    void (*set)(proto::AlignOptions*);
  };
  const Case cases[] = {
      {"refinement.gate_px",
       [](proto::AlignOptions* o) { o->mutable_refinement()->set_gate_px(1e-9); }},
      {"interpreter.orientation_bins",
       [](proto::AlignOptions* o) { o->mutable_interpreter()->set_orientation_bins(4000000000u); }},
      {"interpreter.max_pixels",
       [](proto::AlignOptions* o) { o->mutable_interpreter()->set_max_pixels(uint64_t{1} << 40); }},
  };
  for (const Case& c : cases) {
    proto::AlignOptions o = DefaultOptions();
    c.set(&o);
    proto::AlignOptions back;
    std::string why;
    EXPECT_FALSE(OptionsFromText(OptionsToText(o), &back, &why)) << c.field;
    EXPECT_EQ(why.rfind(std::string("request config: ") + c.field + " must be", 0), 0u) << why;
  }
}

// Every scalar option has an upper bound: its largest value (or an enum value that does not
// exist, or a string too long to be a path) is refused, naming that field.
TEST(WireConvert, EveryOptionHasAnUpperBound) {
  using google::protobuf::FieldDescriptor;
  const auto* top = proto::AlignOptions::descriptor();
  int checked = 0;
  for (int i = 0; i < top->field_count(); ++i) {
    const FieldDescriptor* group = top->field(i);
    const auto* d = group->message_type();
    for (int j = 0; j < d->field_count(); ++j) {
      const FieldDescriptor* f = d->field(j);
      if (f->is_repeated() || f->type() == FieldDescriptor::TYPE_BOOL) continue;
      proto::AlignOptions o = DefaultOptions();
      auto* m = o.GetReflection()->MutableMessage(&o, group);
      const auto* r = m->GetReflection();
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_UINT32:
          r->SetUInt32(m, f, std::numeric_limits<uint32_t>::max());
          break;
        case FieldDescriptor::CPPTYPE_UINT64:
          r->SetUInt64(m, f, std::numeric_limits<uint64_t>::max());
          break;
        case FieldDescriptor::CPPTYPE_DOUBLE:
          r->SetDouble(m, f, 1e300);
          break;
        case FieldDescriptor::CPPTYPE_ENUM:
          r->SetEnumValue(m, f, 99);
          break;
        case FieldDescriptor::CPPTYPE_STRING:
          r->SetString(m, f, std::string(100000, 'x'));
          break;
        default:
          ADD_FAILURE() << f->full_name() << ": a field type this test does not know";
          continue;
      }
      const std::string name = group->name() + "." + f->name();
      try {
        ValidateOptions(o, "test");
        ADD_FAILURE() << name << " has no upper bound";
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind("test: " + name + " ", 0), 0u) << e.what();
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 46);  // the scalar fields of AlignOptions today
}

TEST(WireConvert, AMapWhoseVersionIsNotItsContentsSaysWhichItIs) {
  MapImage map;
  map.width = 4;
  map.height = 3;
  map.pixels.assign(12, 255);
  const uint64_t right = ContentVersion(map);
  MapOut out("m", right + 1, map);
  MapImage back;
  std::string why;
  uint64_t content = 0;
  EXPECT_FALSE(FromWire(*out.sample(), Limits(), &back, &why, &content));
  EXPECT_EQ(content, right);
  char hex[24];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(right));
  EXPECT_NE(why.find(hex), std::string::npos) << why;
  MapOut good("m", right, map);
  content = 0;
  EXPECT_TRUE(FromWire(*good.sample(), Limits(), &back, &why, &content));
  EXPECT_EQ(content, 0u);
}

TEST(WireConvert, NodeStatusRoundTrips) {
  NodeStatusRecord r;
  r.node_id = "scorer@h:1";
  r.kind = "scorer";
  r.host = "h";
  r.pid = 1;
  r.version = "0.1";
  r.config_hash = 0x1234567890abcdefull;
  r.uptime_s = 12.5;
  r.capacity = 2;
  r.load = 1;
  r.jobs_in_flight = 3;
  r.oldest_jobs = {{"a", 4.5}, {"b", 1}};
  r.results_per_min = 17;
  r.results_total = 99;
  r.drops = {{"mapalign/maps", "map '*': size NxN is not positive", 2}};
  NodeStatusOut out(r);
  NodeStatusRecord back;
  std::string why;
  ASSERT_TRUE(FromWire(*out.sample(), Limits(), &back, &why)) << why;
  EXPECT_EQ(back.node_id, r.node_id);
  EXPECT_EQ(back.config_hash, r.config_hash);
  EXPECT_EQ(back.oldest_jobs, r.oldest_jobs);
  ASSERT_EQ(back.drops.size(), 1u);
  EXPECT_EQ(back.drops[0].reason, r.drops[0].reason);
  EXPECT_EQ(back.drops[0].count, 2u);
}

TEST(WireConvert, DropsAreCountedPerTopicAndKindOfFault) {
  EXPECT_EQ(DropReason("map 'a.png': size 0x7 is not positive"),
            "map '*': size NxN is not positive");
  EXPECT_EQ(DropReason("map 'b': size 10x20 is not positive"), "map '*': size NxN is not positive");
  EXPECT_EQ(DropReason("arrangement 'x'@00ab12cd/ff00aa11 bad in XCDR1"),
            "arrangement '*'@* bad in XCDR1");
  Drop("test/drops", "batch 3 of job 'j1': round 7 is not 0 to 3");
  Drop("test/drops", "batch 4 of job 'j2': round 9 is not 0 to 3");
  Drop("test/drops", "something else");
  uint64_t rounds = 0, other = 0;
  for (const DropCounter& d : DropCounters()) {
    if (d.topic != "test/drops") continue;
    if (d.reason == "batch N of job '*': round N is not N to N") rounds = d.count;
    if (d.reason == "something else") other = d.count;
  }
  EXPECT_EQ(rounds, 2u);
  EXPECT_EQ(other, 1u);
  EXPECT_EQ(DroppedCount("test/drops"), 3u);
}

TEST(WireConvert, KeySlotsStayBoundedByTheBatchesHeldAtOnce) {
  KeySlots<BatchId> slots;
  auto batch = [](const std::string& job, uint32_t index) {
    Batch b;
    b.job_id = job;
    b.round = 1;
    b.batch_index = index;
    return b;
  };
  uint32_t slot = 99;
  // 1,000 jobs of 3 batches, each withdrawn before the next job: three slots in all.
  for (int j = 0; j < 1000; ++j) {
    const std::string job = "job" + std::to_string(j);
    for (uint32_t k = 0; k < 3; ++k) EXPECT_EQ(slots.Acquire(IdOf(batch(job, k))), k);
    // A reassignment (another attempt, another scorer) stays in its instance.
    Batch again = batch(job, 1);
    again.attempt = 1;
    again.scorer_id = "other";
    EXPECT_EQ(slots.Acquire(IdOf(again)), 1u);
    for (uint32_t k = 0; k < 3; ++k) {
      ASSERT_TRUE(slots.Release(IdOf(batch(job, k)), &slot));
      EXPECT_EQ(slot, k);
    }
  }
  EXPECT_EQ(slots.held(), 0u);
  EXPECT_FALSE(slots.Release(IdOf(batch("job0", 0)), &slot));  // withdrawn already
  // Slots freed out of order are reused lowest first; the round is part of the identity.
  slots.Acquire(IdOf(batch("a", 0)));
  slots.Acquire(IdOf(batch("a", 1)));
  Batch round2 = batch("a", 0);
  round2.round = 2;
  EXPECT_EQ(slots.Acquire(IdOf(round2)), 2u);
  ASSERT_TRUE(slots.Release(IdOf(batch("a", 1)), &slot));
  ASSERT_TRUE(slots.Release(IdOf(batch("a", 0)), &slot));
  EXPECT_EQ(slots.Acquire(IdOf(batch("b", 0))), 0u);
  EXPECT_EQ(slots.Acquire(IdOf(batch("b", 1))), 1u);
  EXPECT_EQ(slots.Acquire(IdOf(batch("b", 2))), 3u);

  // Results: the same job id from two clients is two results, each in a slot of its own.
  KeySlots<ResultId> results;
  Result mine, theirs;
  mine.job_id = theirs.job_id = "j";
  mine.client = "me";
  theirs.client = "them";
  EXPECT_EQ(results.Acquire(IdOf(mine)), 0u);
  EXPECT_EQ(results.Acquire(IdOf(theirs)), 1u);
  EXPECT_EQ(results.Acquire(IdOf(mine)), 0u);
}

TEST(WireConvert, RecentKeysPushOutTheLeastRecentlyUsed) {
  RecentKeys<int> keys(3);
  EXPECT_FALSE(keys.Insert(1));
  EXPECT_FALSE(keys.Insert(2));
  EXPECT_FALSE(keys.Insert(3));
  // The reference every job asks for stays while one-off keys pass through.
  for (int k = 4; k < 40; ++k) {
    EXPECT_TRUE(keys.Use(1));
    const std::optional<int> out = keys.Insert(k);
    ASSERT_TRUE(out);
    EXPECT_NE(*out, 1);
  }
  EXPECT_TRUE(keys.Use(1));
  EXPECT_TRUE(keys.Use(39));
  EXPECT_FALSE(keys.Use(4));
  EXPECT_FALSE(keys.Insert(39));  // held already: nothing pushed out
}

}  // namespace
}  // namespace mapalign::wire
