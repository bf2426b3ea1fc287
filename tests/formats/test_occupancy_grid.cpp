// Occupancy grids (rows up) <-> images (rows down), and pixel <-> metric frames.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "floor_plan.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"

namespace mapalign {
namespace {

constexpr double kPi = 3.14159265358979323846;

OccupancyGrid SmallGrid() {
  OccupancyGrid g;
  g.width = 3;
  g.height = 2;
  g.frame.resolution = 0.05;
  // Row 0 (at the origin, bottom of the picture): -1, 0, 100; row 1: 65, 25, 50.
  g.cells = {-1, 0, 100, 65, 25, 50};
  return g;
}

TEST(OccupancyGridTest, LastGridRowIsTheFirstImageRow) {
  const MapImage image = GridToImage(SmallGrid(), "grid");
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  // Image row 0 = grid row 1: 65 occupied (>= 0.65), 25 free (<= 0.25), 50 unknown.
  EXPECT_EQ(image.pixels, (std::vector<uint8_t>{kOccupiedGray, kFreeGray, kUnknownGray,
                                                kUnknownGray, kFreeGray, kOccupiedGray}));
}

TEST(OccupancyGridTest, ImageToGridInvertsTheThreeLevels) {
  const MapImage map = testing::Draw(testing::TwoRoomPlan());
  MapFrame frame;
  frame.resolution = 0.1;
  const OccupancyGrid grid = ImageToGrid(map, frame);
  ASSERT_EQ(grid.cells.size(), map.pixels.size());
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const uint8_t v = map.at(x, y);
      const int expected = v == kOccupiedGray ? 100 : v == kFreeGray ? 0 : -1;
      ASSERT_EQ(grid.cells[size_t(map.height - 1 - y) * map.width + x], expected) << x << "," << y;
    }
  }
  EXPECT_EQ(GridToImage(grid, "grid").pixels, map.pixels);
}

TEST(OccupancyGridTest, InconsistentGridsAreInputErrorsNamingThem) {
  auto message = [](const OccupancyGrid& g) -> std::string {
    try {
      GridToImage(g, "rt/robot1/map");
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kInput);
      return e.what();
    }
    return "";
  };
  OccupancyGrid g = SmallGrid();
  g.cells.pop_back();
  EXPECT_NE(message(g).find("rt/robot1/map: occupancy grid of 3x2 cells holds 5"),
            std::string::npos);
  g = SmallGrid();
  g.cells[4] = 101;
  EXPECT_NE(message(g).find("outside -1..100"), std::string::npos);
  g = SmallGrid();
  g.frame.resolution = 0;
  EXPECT_NE(message(g).find("resolution"), std::string::npos);
  g = SmallGrid();
  g.frame.origin_x = std::nan("");
  EXPECT_NE(message(g).find("origin"), std::string::npos);
}

TEST(OccupancyGridTest, SameMapAsImageAndAsGridGivesTheSameArrangement) {
  const MapImage map = testing::Draw(testing::OfficePlan());
  MapFrame frame;
  frame.resolution = 0.05;
  const MapImage through_grid = GridToImage(ImageToGrid(map, frame), "grid");
  const proto::InterpreterOptions options = DefaultOptions().interpreter();
  const Arrangement a = Interpret(map, options), b = Interpret(through_grid, options);
  ASSERT_GT(a.faces.size(), 3u);
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.walls.size(), b.walls.size());
  for (size_t i = 0; i < a.faces.size(); ++i) {
    EXPECT_EQ(a.faces[i].area, b.faces[i].area);
    EXPECT_EQ(a.faces[i].center.x, b.faces[i].center.x);
    EXPECT_EQ(a.faces[i].center.y, b.faces[i].center.y);
  }
}

TEST(MetricFrameTest, PixelCentersLandOnCellCenters) {
  MapFrame f;
  f.resolution = 0.1;
  f.origin_x = 1;
  f.origin_y = 2;
  const Transform t = PixelToMetric(f, 10);
  // Bottom-left pixel (x 0, row 9) is cell (0, 0): its center is half a cell from the origin.
  const Point bottom_left = t.Apply({0, 9});
  EXPECT_NEAR(bottom_left.x, 1.05, 1e-12);
  EXPECT_NEAR(bottom_left.y, 2.05, 1e-12);
  const Point top_left = t.Apply({0, 0});
  EXPECT_NEAR(top_left.x, 1.05, 1e-12);
  EXPECT_NEAR(top_left.y, 2.95, 1e-12);
  // Yaw turns the grid about the origin, counter-clockwise: +x of the grid becomes +y.
  f.origin_yaw = kPi / 2;
  const Point turned = PixelToMetric(f, 10).Apply({0, 9});
  EXPECT_NEAR(turned.x, 1 - 0.05, 1e-12);
  EXPECT_NEAR(turned.y, 2 + 0.05, 1e-12);
  const Point along_x = PixelToMetric(f, 10).Apply({9, 9});  // 9 cells along the grid's x
  EXPECT_NEAR(along_x.x, 1 - 0.05, 1e-12);
  EXPECT_NEAR(along_x.y, 2 + 0.95, 1e-12);
}

TEST(MetricFrameTest, MetricTransformOfAKnownPlacement) {
  // Destination frame = source frame turned by 30 degrees and moved by (4, -1) meters; the
  // two rasters have different resolutions and origins.
  MapFrame src, dst;
  src.resolution = 0.05, src.origin_x = -3, src.origin_y = 1, src.origin_yaw = 0.2;
  dst.resolution = 0.08, dst.origin_x = 2, dst.origin_y = -5, dst.origin_yaw = -0.1;
  const int src_h = 300, dst_h = 200;
  const double yaw = 30 * kPi / 180;
  Transform truth;  // source meters -> destination meters
  truth.m = {std::cos(yaw), -std::sin(yaw), 4, std::sin(yaw), std::cos(yaw), -1};
  Transform dst_inverse;
  ASSERT_TRUE(Invert(PixelToMetric(dst, dst_h), &dst_inverse));
  const Transform pixel = Compose(dst_inverse, Compose(truth, PixelToMetric(src, src_h)));
  const MetricTransform m = ToMetric(pixel, src, src_h, dst, dst_h);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(m.matrix.m[i], truth.m[i], 1e-9) << i;
  EXPECT_NEAR(m.x, 4, 1e-9);
  EXPECT_NEAR(m.y, -1, 1e-9);
  EXPECT_NEAR(m.yaw, yaw, 1e-9);
  EXPECT_NEAR(m.scale, 1, 1e-9);
  // The pixel transform itself is a similarity with scale 0.05 / 0.08 (dst px per src px).
  EXPECT_NEAR(ToSimilarity(pixel).scale, 0.05 / 0.08, 1e-9);
}

TEST(MetricFrameTest, MeasuredResolutionsMoveTheScaleWindowToTheirRatio) {
  const proto::AlignOptions options = DefaultOptions();
  MapFrame fine, coarse, drawing;
  fine.resolution = 0.025, coarse.resolution = 0.1;
  drawing.resolution = 0.0254 / 96, drawing.resolution_measured = false;
  // A source cell of 0.1 m is 4 destination cells of 0.025 m: the window is about 4, within
  // the tolerance (0.15) of it; with no tolerance, the configured window times 4.
  const proto::HypothesizerOptions moved = OptionsForFrames(options, coarse, fine).hypothesizer();
  EXPECT_DOUBLE_EQ(moved.min_scale(), 4 / 1.15);
  EXPECT_DOUBLE_EQ(moved.max_scale(), 4 * 1.15);
  EXPECT_EQ(moved.open_space_scale_ratio(), 0);  // the resolutions tell: no guess from the rooms
  EXPECT_DOUBLE_EQ(OptionsForFrames(options, fine, coarse).hypothesizer().max_scale(), 1.15 / 4);
  proto::AlignOptions wide = options;
  wide.mutable_hypothesizer()->set_measured_scale_tolerance(0);
  EXPECT_DOUBLE_EQ(OptionsForFrames(wide, coarse, fine).hypothesizer().min_scale(), 0.5 * 4);
  EXPECT_DOUBLE_EQ(OptionsForFrames(wide, coarse, fine).hypothesizer().max_scale(), 2.0 * 4);
  // Unknown on one side, a drawing's units, or turned off: about 1, as configured.
  for (const auto& [src, dst] :
       std::vector<std::pair<std::optional<MapFrame>, std::optional<MapFrame>>>{
           {coarse, std::nullopt}, {std::nullopt, fine}, {coarse, drawing}, {drawing, fine}}) {
    EXPECT_EQ(OptionsForFrames(options, src, dst).SerializeAsString(), options.SerializeAsString());
  }
  // Resolutions 20 000x apart (a typo in a YAML) leave the window about 1, not an invalid one.
  MapFrame typo;
  typo.resolution = 500;
  EXPECT_EQ(OptionsForFrames(options, fine, typo).SerializeAsString(), options.SerializeAsString());
  proto::AlignOptions off = options;
  off.mutable_hypothesizer()->set_scale_about_resolutions(false);
  EXPECT_EQ(OptionsForFrames(off, coarse, fine).hypothesizer().min_scale(), 0.5);
}

}  // namespace
}  // namespace mapalign
