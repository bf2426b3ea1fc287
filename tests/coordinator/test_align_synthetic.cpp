// The embedded pipeline (Align) recovers known similarities between synthetic floor plans:
// the destination is a drawn plan, the source a warped (rotated, scaled, shifted), noisy and
// cropped copy of it. Required: within 1 px and 0.3 deg. The pixel error is the RMS over the
// kept room corners, in pixels of the coarser of the two maps (a source drawn at half the
// plan's resolution cannot place a corner better than its own pixel).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

#include "floor_plan.h"
#include "mapalign/coordinator.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

using testing::Distortion;
using testing::FloorPlan;

struct Case {
  std::string name;
  Distortion distortion;  // destination (the plan) -> source pixels
};

double RotationError(double a_deg, double b_deg) {
  const double d = std::fmod(std::abs(a_deg - b_deg), 360.0);
  return d > 180 ? 360 - d : d;
}

// RMS over the room corners inside the kept part of the plan: the estimate maps the corner's
// source position back to the plan.
double CornerRms(const FloorPlan& plan, const Distortion& d, const Transform& estimate) {
  const Transform forward = FromSimilarity(d.similarity);
  const bool cropped = d.keep.x1 > d.keep.x0 && d.keep.y1 > d.keep.y0;
  double sum = 0;
  int n = 0;
  for (const testing::Rect& r : plan.rooms) {
    for (const Point p : {Point{double(r.x0), double(r.y0)}, Point{double(r.x1), double(r.y0)},
                          Point{double(r.x1), double(r.y1)}, Point{double(r.x0), double(r.y1)}}) {
      if (cropped && (p.x < d.keep.x0 || p.x > d.keep.x1 || p.y < d.keep.y0 || p.y > d.keep.y1)) {
        continue;
      }
      const Point back = estimate.Apply(forward.Apply(p));
      sum += (back.x - p.x) * (back.x - p.x) + (back.y - p.y) * (back.y - p.y);
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : INFINITY;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class AlignSynthetic : public ::testing::TestWithParam<Case> {};

TEST_P(AlignSynthetic, RecoversTheKnownSimilarity) {
  const Case& c = GetParam();
  const FloorPlan plan = testing::OfficePlan();
  const MapImage dst = testing::Draw(plan);
  const MapImage src = testing::Distort(dst, c.distortion);
  proto::AlignOptions options = DefaultOptions();
  options.mutable_scorer()->set_threads(2);
  const AlignmentResult r = Align(src, dst, options);
  ASSERT_TRUE(r.aligned) << r.reason;

  Transform truth;
  ASSERT_TRUE(Invert(FromSimilarity(c.distortion.similarity), &truth));
  const Similarity got = ToSimilarity(r.transform), want = ToSimilarity(truth);
  EXPECT_LE(RotationError(got.rotation_deg, want.rotation_deg), 0.3)
      << "rotation " << got.rotation_deg << " want " << want.rotation_deg;
  const double coarse_px = std::max(1.0, want.scale);  // plan pixels per coarser-map pixel
  EXPECT_LE(CornerRms(plan, c.distortion, r.transform) / coarse_px, 1.0)
      << "scale " << got.scale << " want " << want.scale << ", t (" << got.tx << ", " << got.ty
      << ") want (" << want.tx << ", " << want.ty << ")";
}

Distortion Make(Similarity s, int width, int height, double noise, testing::Rect keep) {
  Distortion d;
  d.similarity = s;
  d.width = width;
  d.height = height;
  d.noise_fraction = noise;
  d.keep = keep;
  d.seed = 3;
  return d;
}

INSTANTIATE_TEST_SUITE_P(
    Warps, AlignSynthetic,
    ::testing::Values(Case{"Shift", Make({1.0, 0, 35, -20}, 700, 520, 0, {})},
                      Case{"Rotate30", Make({1.0, 30, 250, -150}, 900, 800, 0, {})},
                      Case{"ScaleHalf", Make({0.55, 0, 20, 30}, 400, 330, 0, {})},
                      Case{"ScaleDouble", Make({1.9, -12, -50, 200}, 1450, 1250, 0, {})},
                      Case{"RotateScaleNoise", Make({1.4, 75, 700, 40}, 1000, 1100, 0.003, {})},
                      Case{"Cropped", Make({0.8, 17, 150, -20}, 700, 560, 0.002, {0, 0, 470, 480})},
                      Case{"UpsideDown", Make({1.2, 180, 800, 620}, 820, 640, 0.001, {})},
                      Case{"RotateShrinkCropNoise",
                           Make({0.7, -60, 0, 420}, 700, 700, 0.004, {200, 0, 640, 480})}),
    [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

// Read upsampled or pooled, the answer is still in the maps' own pixels, and as good.
TEST(AlignReadingScaleTest, TheAnswerIsInTheMapsOwnPixels) {
  const FloorPlan plan = testing::OfficePlan();
  const MapImage dst = testing::Draw(plan);
  const Distortion d = Make({0.8, 17, 150, -20}, 700, 560, 0.002, {0, 0, 470, 480});
  const MapImage src = testing::Distort(dst, d);
  proto::AlignOptions options = DefaultOptions();
  options.mutable_scorer()->set_threads(2);
  options.mutable_interpreter()->set_upsampling(1);
  const AlignmentResult as_read = Align(src, dst, options);
  options.mutable_interpreter()->set_upsampling(2);
  const AlignmentResult upsampled = Align(src, dst, options);
  options.mutable_interpreter()->set_upsampling(1);
  options.mutable_interpreter()->set_downsampling(2);
  const AlignmentResult pooled = Align(src, dst, options);
  ASSERT_TRUE(as_read.aligned) << as_read.reason;
  ASSERT_TRUE(upsampled.aligned) << upsampled.reason;
  ASSERT_TRUE(pooled.aligned) << pooled.reason;
  EXPECT_LE(CornerRms(plan, d, as_read.transform), 1.0);
  EXPECT_LE(CornerRms(plan, d, upsampled.transform), 1.0);
  EXPECT_LE(CornerRms(plan, d, pooled.transform), 2.0);  // to within a pooled pixel
}

// A plan drawn `size` times as large as the others, and a part of it turned, scaled by
// `src_scale` and shifted: the pair is read upsampled or pooled (by itself: upsampling and
// downsampling 0) as `expect` says, and aligned as the same plan drawn at its usual size is.
void ExpectAlignedAtSize(double size, ReadingScale expect, double src_scale = 1.1) {
  const FloorPlan plan = testing::OfficePlan();
  const MapImage full = testing::Draw(plan);
  Distortion to_size;
  to_size.similarity = {size, 0, 0, 0};
  to_size.width = static_cast<int>(full.width * size) + 1;
  to_size.height = static_cast<int>(full.height * size) + 1;
  const MapImage dst = testing::Distort(full, to_size);
  const double s = size * src_scale / 1.1;  // the layout of the source as at 1.1
  const Distortion d = Make({src_scale, 30, 200 * s, -33 * s}, static_cast<int>(800 * s),
                            static_cast<int>(730 * s), 0, {});
  const MapImage src = testing::Distort(dst, d);
  proto::AlignOptions options = DefaultOptions();
  options.mutable_scorer()->set_threads(2);
  const proto::InterpreterOptions& o = options.interpreter();
  const ReadingScale scale = PairReading(DetailOf(src, o), DetailOf(dst, o), o);
  EXPECT_EQ(scale, expect);
  const AlignmentResult r = Align(src, dst, options);
  ASSERT_TRUE(r.aligned) << r.reason;
  Transform truth;
  ASSERT_TRUE(Invert(FromSimilarity(d.similarity), &truth));
  const Similarity got = ToSimilarity(r.transform), want = ToSimilarity(truth);
  EXPECT_LE(RotationError(got.rotation_deg, want.rotation_deg), 1.0);
  EXPECT_NEAR(got.scale, want.scale, 0.02 * want.scale);
  // The truth and the answer put the source's middle at most 1.5 of the plan's pixels read
  // apart.
  const Point middle{src.width / 2.0, src.height / 2.0};
  const Point a = r.transform.Apply(middle), b = truth.Apply(middle);
  EXPECT_LE(std::hypot(a.x - b.x, a.y - b.y), 1.5 * expect.down * expect.dst_pool);
}

// Rooms a few pixels across (a coarse grid, a small scan).
TEST(AlignReadingScaleTest, MapsOfSmallRoomsAreReadUpsampled) { ExpectAlignedAtSize(0.3, {2, 1}); }

// Rooms hundreds of pixels across (a fine grid, a plan exported large).
TEST(AlignReadingScaleTest, MapsOfLargeRoomsAreReadPooled) { ExpectAlignedAtSize(2.5, {1, 2}); }

// A plan exported three times as large as the map it is aligned with (two images: no
// resolutions to tell), outside the configured window [0.5, 2]: the window about the maps' open
// spaces takes it in.
TEST(AlignReadingScaleTest, APlanDrawnThreeTimesAsLargeIsAligned) {
  // The plan pooled twice on its own: a crop's rooms, cut by it, lie nearer their walls.
  ExpectAlignedAtSize(2.5, {1, 1, 1, 2}, 1 / 3.0);
}

// The plan exported four times as large (HL4 in the README): read pooled on its own, so that
// both maps show rooms about as large and the plan is never read whole.
TEST(AlignReadingScaleTest, APlanDrawnFourTimesAsLargeIsReadPooledOnItsOwn) {
  ExpectAlignedAtSize(4, {1, 1, 1, 3}, 1 / 4.0);
}

// And the other way round: a robot's map on a grid three times as fine as the plan's.
TEST(AlignReadingScaleTest, ASourceDrawnThreeTimesAsLargeIsReadPooledOnItsOwn) {
  ExpectAlignedAtSize(1, {1, 1, 3, 1}, 3);
}

}  // namespace
}  // namespace mapalign
