// Confidence: the logistic model over the result's features, and what selection does with it
// on generated pairs (tests/support/pair_generator.h): an `ok` answer is right by the strict
// criterion, a pair of two different buildings is almost never `ok`, and the threshold decides.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"
#include "pair_generator.h"

namespace mapalign {
namespace {

using testing::GeneratedPair;
using testing::PlanStyle;

cli::Verdict Judge(const GeneratedPair& pair, const AlignmentResult& r) {
  cli::GtPair gt;
  gt.src = "src", gt.dst = "dst", gt.env = "generated", gt.kind = "furnished->layout";
  gt.n_keypoints = static_cast<int>(pair.src_keypoints.size());
  gt.src_keypoints = pair.src_keypoints;
  gt.dst_keypoints = pair.dst_keypoints;
  gt.rms_residual = pair.rms_residual;
  return cli::Judge(gt, r.has_estimate ? std::optional<Transform>(r.transform) : std::nullopt);
}

bool Right(const GeneratedPair& pair, const AlignmentResult& r) { return Judge(pair, r).success; }

GeneratedPair Pair(PlanStyle style, unsigned seed, bool symbols = false) {
  testing::PairRecipe recipe;
  recipe.seed = seed;
  return testing::MakePair(testing::GeneratePlan(style, seed, symbols), recipe);
}

AlignmentResult AlignPair(const MapImage& src, const MapImage& dst,
                          const proto::AlignOptions& options) {
  return AlignArrangements(Interpret(src, options.interpreter()),
                           Interpret(dst, options.interpreter()), options);
}

TEST(PairGenerator, IsDeterministicAndItsTruthMapsTheKeypoints) {
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kIdentical, PlanStyle::kTwoAngles,
                                PlanStyle::kRingHall, PlanStyle::kCurvedWing}) {
    const GeneratedPair a = Pair(style, 7), b = Pair(style, 7);
    EXPECT_EQ(a.src.pixels, b.src.pixels);
    EXPECT_EQ(a.dst.pixels, b.dst.pixels);
    ASSERT_GE(a.src_keypoints.size(), 3u);
    for (size_t i = 0; i < a.src_keypoints.size(); ++i) {
      const Point p = a.truth.Apply(a.src_keypoints[i]);
      EXPECT_NEAR(p.x, a.dst_keypoints[i].x, 1e-6);
      EXPECT_NEAR(p.y, a.dst_keypoints[i].y, 1e-6);
    }
    const Similarity s = ToSimilarity(a.truth);
    EXPECT_GE(1 / s.scale, 0.7 - 1e-9);
    EXPECT_LE(1 / s.scale, 1.4 + 1e-9);
    EXPECT_GT(a.kept_fraction, 0.05);
  }
}

// A bent source (make_pairs --bend): no similarity maps every keypoint, the truth is their
// least-squares fit and the residual what it leaves; without a bend the pair is as it was.
TEST(PairGenerator, ABentSourceHasTheLeastSquaresTruthAndItsResidual) {
  const MapImage plan = testing::GeneratePlan(PlanStyle::kRooms, 3);
  testing::PairRecipe recipe;
  recipe.seed = 3;
  const GeneratedPair straight = testing::MakePair(plan, recipe);
  EXPECT_EQ(straight.rms_residual, 0);
  recipe.bend_deg = 0;
  EXPECT_EQ(testing::MakePair(plan, recipe).src.pixels, straight.src.pixels);
  recipe.bend_deg = 40;
  const GeneratedPair bent = testing::MakePair(plan, recipe);
  EXPECT_NE(bent.src.pixels, straight.src.pixels);
  EXPECT_GT(bent.rms_residual, 1.0);
  Transform fit;
  ASSERT_TRUE(FitSimilarity(bent.src_keypoints, bent.dst_keypoints, &fit));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(fit.m[k], bent.truth.m[k], 1e-9);
  AlignmentResult truth;
  truth.has_estimate = true;
  truth.transform = bent.truth;
  const cli::Verdict v = Judge(bent, truth);
  EXPECT_TRUE(v.success);
  EXPECT_NEAR(*v.excess, 0, 1e-6);
}

// An architect's symbols are ink added to the same building: inside rooms (door leaves and
// arcs, labels) and in window openings of the outer wall, whose ends stay wall.
TEST(PairGenerator, SymbolsAreInkOnTheSameBuilding) {
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kIdentical}) {
    const MapImage plain = testing::GeneratePlan(style, 3);
    const MapImage drawn = testing::GeneratePlan(style, 3, true);
    ASSERT_EQ(plain.width, drawn.width);
    ASSERT_EQ(plain.height, drawn.height);
    size_t ink = 0, opened = 0;
    for (size_t i = 0; i < plain.pixels.size(); ++i) {
      if (plain.pixels[i] == 127) {
        EXPECT_EQ(drawn.pixels[i], 127) << i;
      }
      ink += plain.pixels[i] == 255 && drawn.pixels[i] == 0;
      opened += plain.pixels[i] == 0 && drawn.pixels[i] == 255;
    }
    EXPECT_GT(ink, 500u) << testing::PlanStyleName(style);
    EXPECT_LT(opened, ink) << testing::PlanStyleName(style);
  }
}

// The ring hall's plan is read with its core as an island: the hall's face has a hole.
TEST(PairGenerator, ARingHallPlanHasAFaceWithAHole) {
  int with_hole = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const Arrangement a = Interpret(testing::GeneratePlan(PlanStyle::kRingHall, seed),
                                    DefaultOptions().interpreter());
    for (const Face& f : a.faces) with_hole += f.holes.empty() ? 0 : 1;
  }
  EXPECT_GE(with_hole, 3);
}

// Equal rooms along a corridor with no end room: every crop of such a building fits a half turn
// of itself, so it is drawn as ambiguous; with an end room in view a crop is placeable, and the
// generator draws crops until one is.
TEST(PairGenerator, CropsThatFitAnotherPlaceAsWellAreDrawnAgain) {
  int ambiguous = 0, drawn = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const MapImage plan = testing::GeneratePlan(PlanStyle::kIdentical, seed);
    testing::PairRecipe any;
    any.seed = seed;
    any.identifiable_only = false;
    testing::PairRecipe placeable = any;
    placeable.identifiable_only = true;
    const GeneratedPair a = testing::MakePair(plan, any), p = testing::MakePair(plan, placeable);
    ambiguous += a.other_agreement >= any.max_other_agreement;
    drawn += p.other_agreement < placeable.max_other_agreement;
    // A crop is ambiguous or not whatever the recipe says: the first draw is the same.
    if (a.other_agreement < any.max_other_agreement) {
      EXPECT_EQ(a.src.pixels, p.src.pixels);
    }
  }
  EXPECT_GT(ambiguous, 0);          // equal rooms make look-alike crops
  EXPECT_GT(drawn, 8 - ambiguous);  // and some were drawn again into placeable ones
  // A building of rooms of random sizes has none.
  for (unsigned seed = 1; seed <= 3; ++seed) {
    EXPECT_LT(Pair(PlanStyle::kRooms, seed).other_agreement, 0.95) << "seed " << seed;
  }
}

// A map bent by drift (here by 40 degrees across it, about the most of the Halmstad sensor
// maps): ICP registers the part that fits best and turns the rest off by the bend; the
// compromise over its parts (RefinementOptions.bend_parts) lands nearer the least-squares truth.
TEST(Refinement, BentMapsLandNearerTheTruthWithTheCompromiseOfTheirParts) {
  const proto::AlignOptions with = DefaultOptions();
  proto::AlignOptions without = with;
  without.mutable_refinement()->set_bend_parts(0);
  double error_with = 0, error_without = 0;
  int right_with = 0, right_without = 0;
  // Of seeds 1-8, these are placed right (2 and 8 are placed elsewhere with either).
  for (const unsigned seed : {1u, 3u, 4u, 5u, 6u, 7u}) {
    testing::PairRecipe recipe;
    recipe.seed = seed;
    recipe.bend_deg = 40;
    const GeneratedPair pair =
        testing::MakePair(testing::GeneratePlan(PlanStyle::kRooms, seed), recipe);
    const cli::Verdict a = Judge(pair, AlignPair(pair.src, pair.dst, with));
    const cli::Verdict b = Judge(pair, AlignPair(pair.src, pair.dst, without));
    ASSERT_TRUE(a.score && b.score) << "seed " << seed;
    error_with += *a.score, error_without += *b.score;
    right_with += a.success, right_without += b.success;
  }
  EXPECT_LT(error_with, 0.9 * error_without);
  EXPECT_GE(right_with, right_without);
}

TEST(Confidence, IsTheLogisticOfTheWeightedFeatures) {
  proto::ConfidenceOptions options;
  for (double w :
       {0.5, 1.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0, 3.0, -4.0, 5.0, 6.0, 7.0, 8.0, 9.0, -1.5}) {
    options.add_weights(w);
  }
  ConfidenceFeatures f;
  f.quality = 0.3;
  f.score = 0.2;       // weight 0
  f.runner_up = 0.85;  // near_tie = (0.85 - 0.7) / 0.3
  f.faces = 0.1;
  f.conflict = 0.0016;          // conflict_root 0.04, clean 1 - 0.0016 / 0.005
  f.rival_conflict = 0.004;     // rival_excluded = near_tie x (1 - 0.0016 / 0.004)
  f.wall_forward = 0.5;         // weight 0, and walls_landed = 0.5 x inside
  f.inside = 0.4;               // weight 0
  f.reverse_conflict = 0.0025;  // reverse_conflict_root 0.05
  f.dst_structure = 0.7;
  const double z = 0.5 + 0.3 - 2 * 0.85 + 3 * 0.1 - 4 * 0.5 + 5 * 0.04 + 6 * (0.5 * 0.6) +
                   7 * (1 - 0.32) + 8 * 0.2 + 9 * 0.05 - 1.5 * 0.7;
  EXPECT_NEAR(Confidence(f, options), 1 / (1 + std::exp(-z)), 1e-12);
  // No rival, or one with no conflict, rules nothing out.
  f.rival_conflict = 0;
  EXPECT_NEAR(Confidence(f, options), 1 / (1 + std::exp(-(z - 6 * 0.3))), 1e-12);
  // A placement that overlaps no region of the destination is no alignment, whatever the rest.
  f.score = 0;
  EXPECT_EQ(Confidence(f, options), 0);
}

// A rival as good as the winner is a coin toss, however sure the model is of the winner's fit;
// a rival whose open space lies on twice the winner's walls is ruled out, and so no tie.
TEST(Confidence, ATieNotRuledOutByOpenSpaceIsAtMostEvenOdds) {
  proto::ConfidenceOptions options;
  options.add_weights(10);  // the model alone: sigmoid(10)
  for (int k = 0; k < 15; ++k) options.add_weights(0);
  ConfidenceFeatures f;
  f.score = 0.4;
  f.runner_up = 0.999;
  EXPECT_DOUBLE_EQ(Confidence(f, options), 0.5);
  f.conflict = 0.002, f.rival_conflict = 0.003;  // more open space on walls, not twice as much
  EXPECT_DOUBLE_EQ(Confidence(f, options), 0.5);
  f.rival_conflict = 0.004;
  EXPECT_NEAR(Confidence(f, options), 1 / (1 + std::exp(-10.0)), 1e-12);
  f.rival_conflict = 0, f.runner_up = 0.99;  // near, not a tie
  EXPECT_NEAR(Confidence(f, options), 1 / (1 + std::exp(-10.0)), 1e-12);
}

TEST(Confidence, TheCalibrationCurveMapsTheModelOutput) {
  proto::ConfidenceOptions options;
  for (int k = 0; k < 16; ++k) options.add_weights(0);
  ConfidenceFeatures f;  // the model gives sigmoid(0) = 0.5
  f.score = 0.2;
  for (double k : {0.2, 0.0, 0.6, 0.8, 0.9, 1.0}) options.add_calibration(k);
  EXPECT_DOUBLE_EQ(Confidence(f, options), 0.6);  // (0.5 - 0.2) / 0.4 of the way to 0.8
  options.set_weights(0, -10);                    // below the first knot: flat
  EXPECT_DOUBLE_EQ(Confidence(f, options), 0.0);
  options.set_weights(0, 10);  // beyond the last knot: flat
  EXPECT_DOUBLE_EQ(Confidence(f, options), 1.0);
}

TEST(Confidence, OkAnswersOnGeneratedPairsAreRight) {
  const proto::AlignOptions options = DefaultOptions();
  int ok = 0;
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kTwoAngles, PlanStyle::kCurvedWing}) {
    for (unsigned seed = 1; seed <= 4; ++seed) {
      const GeneratedPair pair = Pair(style, seed);
      const AlignmentResult r = AlignPair(pair.src, pair.dst, options);
      ASSERT_TRUE(r.aligned || !r.has_estimate || r.reason.rfind("low_confidence", 0) == 0)
          << r.reason;
      EXPECT_GE(r.confidence, 0);
      EXPECT_LE(r.confidence, 1);
      if (r.aligned) {
        ++ok;
        EXPECT_TRUE(Right(pair, r)) << testing::PlanStyleName(style) << " seed " << seed
                                    << ": ok with confidence " << r.confidence << " but wrong";
      }
    }
  }
  EXPECT_GE(ok, 3) << "too few confident answers to mean anything";
}

// CAD draws a wall as its two edges with white between (make_pairs --hollow, seed 7: 272/280
// right, 99.6 % of the ok ones right); the robot's map has it solid. Of these four pairs, solid
// plans give three right answers, hollow ones two.
TEST(Confidence, PlansWithHollowWallsAlignAndOkAnswersAreRight) {
  const proto::AlignOptions options = DefaultOptions();
  int right = 0;
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kIdentical}) {
    for (unsigned seed = 1; seed <= 2; ++seed) {
      testing::PairRecipe recipe;
      recipe.seed = seed;
      recipe.hollow_walls = true;
      const GeneratedPair pair = testing::MakePair(testing::GeneratePlan(style, seed), recipe);
      const AlignmentResult r = AlignPair(pair.src, pair.dst, options);
      right += Right(pair, r);
      if (r.aligned) {
        EXPECT_TRUE(Right(pair, r)) << testing::PlanStyleName(style) << " " << seed;
      }
    }
  }
  EXPECT_GE(right, 2);
}

// Door leaves and arcs, windows and labels (make_pairs --symbols, seed 11: 150/160 right,
// 98.7 % of the ok ones right) may cost an answer, but do not make a wrong one confident.
TEST(Confidence, OkAnswersOnPlansDrawnWithSymbolsAreRight) {
  const proto::AlignOptions options = DefaultOptions();
  int ok = 0;
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kIdentical}) {
    for (unsigned seed = 1; seed <= 2; ++seed) {
      const GeneratedPair pair = Pair(style, seed, true);
      const AlignmentResult r = AlignPair(pair.src, pair.dst, options);
      if (!r.aligned) continue;
      ++ok;
      EXPECT_TRUE(Right(pair, r)) << testing::PlanStyleName(style) << " seed " << seed;
    }
  }
  EXPECT_GE(ok, 2) << "too few confident answers to mean anything";
}

// A source from one building against the plan of another has no right answer. Generated plans
// share suites of rooms now and then (two-building sets: 2 of 1535 pairs ok, README
// "Confidence"); of ten such pairs at most one may pass, and the others say why they do not.
TEST(Confidence, TwoDifferentBuildingsAreAlmostNeverOk) {
  const proto::AlignOptions options = DefaultOptions();
  int ok = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const GeneratedPair a = Pair(PlanStyle::kRooms, seed);
    const MapImage other = testing::GeneratePlan(PlanStyle::kRooms, seed + 100);
    const AlignmentResult r = AlignPair(a.src, other, options);
    const ConfidenceFeatures& f = r.features;
    if (r.aligned) {
      ++ok;
      std::printf(
          "seed %u: ok with confidence %.4f (quality %.3f, score %.3f, runner_up %.3f, "
          "walls %.3f/%.3f, inside %.3f, support %.3f, faces %.3f)\n",
          seed, r.confidence, f.quality, f.score, f.runner_up, f.wall_forward, f.wall_reverse,
          f.inside, f.support, f.faces);
    } else if (r.has_estimate) {
      EXPECT_EQ(r.reason.rfind("low_confidence", 0), 0u) << r.reason;
    }
  }
  EXPECT_LE(ok, 1);
}

TEST(Confidence, TheThresholdDecidesWhatIsOk) {
  const GeneratedPair pair = Pair(PlanStyle::kRooms, 1);
  proto::AlignOptions options = DefaultOptions();
  // Uncalibrated, the logistic's output stays below 1, which a threshold of 1 then refuses.
  options.mutable_confidence()->clear_calibration();
  options.mutable_confidence()->set_threshold(0);
  const AlignmentResult all = AlignPair(pair.src, pair.dst, options);
  ASSERT_TRUE(all.aligned);
  options.mutable_confidence()->set_threshold(1);
  const AlignmentResult none = AlignPair(pair.src, pair.dst, options);
  EXPECT_FALSE(none.aligned);
  EXPECT_TRUE(none.has_estimate);
  EXPECT_EQ(none.reason.rfind("low_confidence", 0), 0u) << none.reason;
  // The estimate and its confidence do not depend on the threshold.
  EXPECT_EQ(none.transform.m, all.transform.m);
  EXPECT_EQ(none.confidence, all.confidence);
}

// Furnished, cropped rooms that region overlap misranks (bench/make_pairs seed 1, rooms 2, 21,
// 25, 27, 28, 32 and 34): the right transform ranked 11th to 154th by match score, its walls
// agreeing better than the winner's. Refining the hypotheses whose walls agree best places most.
// Frontier lines (which close the rooms the crop cuts) place most of them by region overlap
// alone; the screening is measured without them, where it was needed (none placed when the
// first ICP gate was 15 px, 2 of 7 at 33 px; screened 6). Wall-profile hypotheses,
// which do not come from the cut-up rooms at all, place most of them too.
TEST(Selection, WallScreenedCandidatesPlaceRoomsCutUpByFurnitureAndCrops) {
  proto::AlignOptions screened = DefaultOptions();
  screened.mutable_interpreter()->set_frontier_lines(false);
  screened.mutable_hypothesizer()->set_cut_faces(false);  // places one more pair by itself
  screened.mutable_hypothesizer()->set_wall_profile_hypotheses(0);
  // Solid furniture against walls read as walls, as when these pairs were picked (read as fill,
  // it places one more without the screening).
  screened.mutable_interpreter()->set_fill_depth_px(0);
  // The best 8 by score, as when these pairs were picked (the best 16 place 4 of them).
  screened.mutable_refinement()->set_candidates(8);
  proto::AlignOptions plain = screened;
  plain.mutable_refinement()->set_wall_candidates(0);
  proto::AlignOptions frontier = plain;
  frontier.mutable_interpreter()->set_frontier_lines(true);
  proto::AlignOptions profiles = plain;
  profiles.mutable_hypothesizer()->set_wall_profile_hypotheses(
      DefaultOptions().hypothesizer().wall_profile_hypotheses());
  int right_screened = 0, right_plain = 0, right_frontier = 0, right_profiles = 0;
  for (unsigned seed : {101013u, 103502u, 104026u, 104288u, 104419u, 104943u, 105205u}) {
    const GeneratedPair pair = Pair(PlanStyle::kRooms, seed);
    const Arrangement src = Interpret(pair.src, screened.interpreter());
    const Arrangement dst = Interpret(pair.dst, screened.interpreter());
    right_screened += Right(pair, AlignArrangements(src, dst, screened));
    right_plain += Right(pair, AlignArrangements(src, dst, plain));
    right_frontier +=
        Right(pair, AlignArrangements(Interpret(pair.src, frontier.interpreter()),
                                      Interpret(pair.dst, frontier.interpreter()), frontier));
    right_profiles += Right(pair, AlignArrangements(src, dst, profiles));
  }
  // Refinement's wide first gate (refinement.gate_px) pulls two of them in by itself.
  EXPECT_LE(right_plain, 2);
  EXPECT_GE(right_screened, 5);
  EXPECT_GE(right_frontier, 5);
  EXPECT_GE(right_profiles, 5);
}

}  // namespace
}  // namespace mapalign
