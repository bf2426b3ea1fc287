// LoadSvg: geometry, styles, units and raster of SVG floor plans, and refusal of hostile files.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "mapalign/formats.h"
#include "mapalign/image_io.h"
#include "mapalign/options.h"
#include "svg_path.h"
#include "svg_syntax.h"

namespace mapalign {
namespace {

constexpr double kPi = 3.14159265358979323846;

proto::FormatOptions Options() { return DefaultOptions().formats(); }

std::string Svg(const std::string& body,
                const std::string& root_attributes = R"svg(width="100" height="100")svg") {
  return R"svg(<svg xmlns="http://www.w3.org/2000/svg" )svg" + root_attributes + ">" + body +
         "</svg>";
}

LoadedMap Load(const std::string& text, const proto::FormatOptions& options = Options(),
               uint64_t max_pixels = 50000000) {
  return LoadSvg("plan.svg", text, options, max_pixels);
}

// Loading fails with kInput, a message starting with the file, and containing `fragment`.
void ExpectRefused(const std::string& text, const std::string& fragment,
                   const proto::FormatOptions& options = Options(),
                   uint64_t max_pixels = 50000000) {
  try {
    Load(text, options, max_pixels);
    ADD_FAILURE() << "accepted; expected an error containing: " << fragment;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kInput) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("plan.svg: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

void ExpectSegment(const Segment& s, double ax, double ay, double bx, double by) {
  EXPECT_NEAR(s.a.x, ax, 1e-9);
  EXPECT_NEAR(s.a.y, ay, 1e-9);
  EXPECT_NEAR(s.b.x, bx, 1e-9);
  EXPECT_NEAR(s.b.y, by, 1e-9);
}

// The subpaths of path data in user units (identity transform).
std::vector<svg_internal::Subpath> Flatten(const std::string& d, double tolerance = 0.25) {
  svg_internal::SegmentBudget budget(1000000);
  svg_internal::PathBuilder builder(Transform{}, tolerance, &budget);
  svg_internal::ParsePathData(d, &builder);
  return builder.TakeSubpaths();
}

void ExpectPoints(const svg_internal::Subpath& s, const std::vector<Point>& expected) {
  ASSERT_EQ(s.points.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(s.points[i].x, expected[i].x, 1e-9) << i;
    EXPECT_NEAR(s.points[i].y, expected[i].y, 1e-9) << i;
  }
}

int CountPixels(const MapImage& image, uint8_t value) {
  int n = 0;
  for (uint8_t p : image.pixels) n += p == value;
  return n;
}

TEST(SvgGeometry, NestedGroupsTransformsAndElementsGiveExactSegments) {
  // Scale 1, no viewBox: raster = user - 0.5.
  const std::string body = R"svg(
    <metadata><rect width="5" height="5"/></metadata>
    <defs><rect id="unused" width="50" height="50"/></defs>
    <g transform="translate(10,20)" stroke="black" fill="none">
      <g transform="rotate(90)"><line x1="0" y1="0" x2="10" y2="0"/></g>
      <g transform="scale(2) matrix(1 0 0 1 5 0)" fill="#000" stroke="none">
        <rect x="1" y="2" width="3" height="4"/>
      </g>
      <g transform="rotate(90 5 5)"><line x1="5" y1="0" x2="5" y2="5"/></g>
    </g>
    <polyline points="0,0 10,0 10,10" fill="none" stroke="black"/>
    <polygon points="20,0 30,0 30,10"/>
    <path d="M 50 50 h 10 v 10 z" style="fill:none;stroke:#000000"/>
    <rect x="70" y="70" width="5" height="5" display="none"/>
    <rect x="70" y="70" width="5" height="5" style="visibility:hidden"/>
    <rect x="70" y="70" width="5" height="5" fill="none"/>
    <text x="5" y="5">ignored</text>
    <g opacity="0"><rect x="70" y="70" width="5" height="5"/></g>)svg";
  const LoadedMap map = Load(Svg(body, R"svg(width="200" height="100")svg"));
  EXPECT_EQ(map.format, "svg");
  EXPECT_EQ(map.path, "plan.svg");
  EXPECT_EQ(map.image.width, 200);
  EXPECT_EQ(map.image.height, 100);
  EXPECT_FALSE(map.frame.has_value());
  const std::vector<Segment>& w = map.image.drawn_walls;
  ASSERT_EQ(w.size(), 1u + 4 + 1 + 2 + 3 + 3);
  // translate(10,20) rotate(90): (0,0) -> (10,20), (10,0) -> (10,30).
  ExpectSegment(w[0], 9.5, 19.5, 9.5, 29.5);
  // translate(10,20) scale(2) translate(5,0): the rect (1,2)-(4,6) -> (22,24)-(28,32), closed.
  ExpectSegment(w[1], 21.5, 23.5, 27.5, 23.5);
  ExpectSegment(w[2], 27.5, 23.5, 27.5, 31.5);
  ExpectSegment(w[3], 27.5, 31.5, 21.5, 31.5);
  ExpectSegment(w[4], 21.5, 31.5, 21.5, 23.5);
  // rotate(90 5 5) maps (5,0) -> (10,5) and (5,5) -> (5,5); then translate(10,20).
  ExpectSegment(w[5], 19.5, 24.5, 14.5, 24.5);
  // An open polyline: no closing segment.
  ExpectSegment(w[6], -0.5, -0.5, 9.5, -0.5);
  ExpectSegment(w[7], 9.5, -0.5, 9.5, 9.5);
  // A filled polygon (fill defaults to black): its three edges.
  ExpectSegment(w[8], 19.5, -0.5, 29.5, -0.5);
  ExpectSegment(w[9], 29.5, -0.5, 29.5, 9.5);
  ExpectSegment(w[10], 29.5, 9.5, 19.5, -0.5);
  ExpectSegment(w[11], 49.5, 49.5, 59.5, 49.5);
  ExpectSegment(w[12], 59.5, 49.5, 59.5, 59.5);
  ExpectSegment(w[13], 59.5, 59.5, 49.5, 49.5);
}

TEST(SvgGeometry, SkewAndTransformListsComposeLeftToRight) {
  const Transform skew = svg_internal::ParseTransformList("skewX(45)");
  EXPECT_NEAR(skew.Apply({0, 10}).x, 10, 1e-12);
  EXPECT_NEAR(svg_internal::ParseTransformList("skewY(45)").Apply({10, 0}).y, 10, 1e-12);
  // translate(10) after scale(2): (1,1) -> (2,2) -> (12,2).
  const Transform list = svg_internal::ParseTransformList("translate(10) ,scale(2)");
  EXPECT_NEAR(list.Apply({1, 1}).x, 12, 1e-12);
  EXPECT_NEAR(list.Apply({1, 1}).y, 2, 1e-12);
  EXPECT_THROW(svg_internal::ParseTransformList("rotate(1 2)"), svg_internal::SvgError);
  EXPECT_THROW(svg_internal::ParseTransformList("scale(1e300) scale(1e300)"),
               svg_internal::SvgError);
  EXPECT_THROW(svg_internal::ParseTransformList("frobnicate(1)"), svg_internal::SvgError);
}

TEST(SvgGeometry, CircleAndRoundedRectAreFlattenedOnTheCurve) {
  const LoadedMap map =
      Load(Svg(R"svg(<circle cx="50.5" cy="40.5" r="20" fill="none" stroke="black"/>
      <rect x="10" y="70" width="40" height="20" rx="5" fill="none" stroke="black"/>)svg"));
  double max_sagitta = 0;
  int on_circle = 0;
  for (const Segment& s : map.image.drawn_walls) {
    if (s.a.y > 65) continue;  // the rect
    ++on_circle;
    EXPECT_NEAR(std::hypot(s.a.x - 50, s.a.y - 40), 20, 1e-9);
    EXPECT_NEAR(std::hypot(s.b.x - 50, s.b.y - 40), 20, 1e-9);
    const Point mid{(s.a.x + s.b.x) / 2, (s.a.y + s.b.y) / 2};
    max_sagitta = std::max(max_sagitta, 20 - std::hypot(mid.x - 50, mid.y - 40));
  }
  EXPECT_GT(on_circle, 8);
  EXPECT_LE(max_sagitta, 0.25 + 1e-9);
  // The rounded rect's straight sides are there, shortened by the radius.
  bool top_side = false;
  for (const Segment& s : map.image.drawn_walls) {
    if (std::abs(s.a.y - 69.5) < 1e-9 && std::abs(s.b.y - 69.5) < 1e-9) {
      top_side = std::abs(s.a.x - 14.5) < 1e-9 && std::abs(s.b.x - 44.5) < 1e-9;
    }
  }
  EXPECT_TRUE(top_side);
}

TEST(SvgPathData, AbsoluteRelativeAndImplicitCommands) {
  auto subpaths = Flatten("M10,20L30,40l5-5H0h1V3v-1Z");
  ASSERT_EQ(subpaths.size(), 1u);
  EXPECT_TRUE(subpaths[0].closed);
  ExpectPoints(subpaths[0], {{10, 20}, {30, 40}, {35, 35}, {0, 35}, {1, 35}, {1, 3}, {1, 2}});

  // After a moveto, further pairs are linetos (relative after m).
  subpaths = Flatten("M 0 0 10 0 10 10 m 1 1 2 2 3 3");
  ASSERT_EQ(subpaths.size(), 2u);
  EXPECT_FALSE(subpaths[0].closed);
  ExpectPoints(subpaths[0], {{0, 0}, {10, 0}, {10, 10}});
  ExpectPoints(subpaths[1], {{11, 11}, {13, 13}, {16, 16}});

  // Number syntax: exponents, leading dots, signs as separators, no separator before a dot.
  subpaths = Flatten("M-.5.5L1e1-1e-1 2E+1,.25l+1-1");
  ExpectPoints(subpaths[0], {{-0.5, 0.5}, {10, -0.1}, {20, 0.25}, {21, -0.75}});

  // Drawing on after closepath starts a new subpath at the closed one's start.
  subpaths = Flatten("M 10 10 l 5 0 z l 0 5 M 1 1 Z");
  ASSERT_EQ(subpaths.size(), 3u);
  ExpectPoints(subpaths[0], {{10, 10}, {15, 10}});
  EXPECT_TRUE(subpaths[0].closed);
  ExpectPoints(subpaths[1], {{10, 10}, {10, 15}});
  EXPECT_FALSE(subpaths[1].closed);
  ExpectPoints(subpaths[2], {{1, 1}});

  for (const char* bad : {"L 1 2", "M 1", "M 1 2 L", "M 1 2 X 3", "M 0 0 Z 5", "M 0 0 L 1,,2",
                          "M 0 0 A 1 1 0 2 0 5 5", "M 0 0 L inf 1", "M 0 0 L 1e999 1"}) {
    EXPECT_THROW(Flatten(bad), svg_internal::SvgError) << bad;
  }
}

TEST(SvgPathData, CubicAndQuadraticCurvesStayWithinTolerance) {
  const double tolerance = 0.25;
  auto cubic = [](double t) {
    // M0 0 C 0 100 100 100 100 0
    const double s = 1 - t;
    return Point{3 * s * t * t * 100 + t * t * t * 100, 3 * s * s * t * 100 + 3 * s * t * t * 100};
  };
  auto subpaths = Flatten("M0 0 C 0 100 100 100 100 0", tolerance);
  ASSERT_EQ(subpaths.size(), 1u);
  const std::vector<Point>& p = subpaths[0].points;
  ASSERT_GT(p.size(), 4u);
  const int n = static_cast<int>(p.size()) - 1;
  for (int i = 0; i <= n; ++i) {  // vertices at uniform parameter steps, on the curve
    EXPECT_NEAR(p[i].x, cubic(double(i) / n).x, 1e-9);
    EXPECT_NEAR(p[i].y, cubic(double(i) / n).y, 1e-9);
  }
  for (int i = 0; i < n; ++i) {  // the curve between stays within tolerance of the chord
    for (int k = 1; k < 16; ++k) {
      const Point c = cubic((i + k / 16.0) / n);
      const double dx = p[i + 1].x - p[i].x, dy = p[i + 1].y - p[i].y;
      const double distance =
          std::abs(dx * (c.y - p[i].y) - dy * (c.x - p[i].x)) / std::hypot(dx, dy);
      EXPECT_LE(distance, tolerance);
    }
  }
  // S reflects the previous control point: this S continues the curve symmetrically.
  subpaths = Flatten("M0 0 C 0 50 50 50 50 0 S 100 -50 100 0", tolerance);
  EXPECT_NEAR(subpaths[0].points.back().x, 100, 1e-12);
  // The reflected control point (50,-50) puts the second half below the axis (y < 0).
  bool below = false;
  for (const Point& q : subpaths[0].points) below |= q.x > 50 && q.y < -1;
  EXPECT_TRUE(below);
  // Q and T: the T's control point is the reflection (30, -20) of (10, 20) about (20, 0).
  subpaths = Flatten("M0 0 Q 10 20 20 0 T 40 0", tolerance);
  for (const Point& q : subpaths[0].points) {
    if (q.x <= 20) {
      // x = 20 t, y = 2 t (1 - t) 20 on the first piece.
      const double t = q.x / 20;
      EXPECT_NEAR(q.y, 40 * t * (1 - t), 1e-9);
    } else {
      const double t = (q.x - 20) / 20;
      EXPECT_NEAR(q.y, -40 * t * (1 - t), 1e-9);
    }
  }
  EXPECT_NEAR(subpaths[0].points.back().x, 40, 1e-12);
}

TEST(SvgPathData, ArcsFollowTheEllipse) {
  // A half circle above the axis (sweep 1: clockwise on screen) with center (50, 0).
  auto subpaths = Flatten("M 0 0 A 50 50 0 0 1 100 0");
  const std::vector<Point>& p = subpaths[0].points;
  ASSERT_GT(p.size(), 8u);
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(std::hypot(p[i].x - 50, p[i].y), 50, 1e-9);
    EXPECT_LE(p[i].y, 1e-9);
    if (i > 0) {
      const Point mid{(p[i].x + p[i - 1].x) / 2, (p[i].y + p[i - 1].y) / 2};
      EXPECT_LE(50 - std::hypot(mid.x - 50, mid.y), 0.25 + 1e-9);
    }
  }
  // Radii too small are scaled up: the same half circle.
  subpaths = Flatten("M 0 0 a 1 1 0 0 0 100 0");
  for (const Point& q : subpaths[0].points) {
    EXPECT_NEAR(std::hypot(q.x - 50, q.y), 50, 1e-9);
    EXPECT_GE(q.y, -1e-9);  // sweep 0: below the axis on screen
  }
  // Large arc, rotated ellipse: endpoints exact, every point on the ellipse.
  subpaths = Flatten("M 10 0 A 20 10 30 1 1 0 10");
  EXPECT_NEAR(subpaths[0].points.back().x, 0, 1e-12);
  EXPECT_NEAR(subpaths[0].points.back().y, 10, 1e-12);
  // Zero radius: a straight line; a huge radius, small arc: straight as well.
  ExpectPoints(Flatten("M 0 0 A 0 5 0 0 1 10 0")[0], {{0, 0}, {10, 0}});
  ExpectPoints(Flatten("M 0 0 A 1e300 1e300 0 0 1 10 0")[0], {{0, 0}, {10, 0}});
}

TEST(SvgUnits, MillimetersGiveAFrame) {
  const LoadedMap map = Load(Svg(R"svg(<line x1="10" y1="0" x2="10" y2="50" stroke="black"/>)svg",
                                 R"svg(width="100mm" height="50mm" viewBox="0 0 100 50")svg"));
  // 100 mm = 377.95 CSS px.
  EXPECT_EQ(map.image.width, 378);
  EXPECT_EQ(map.image.height, 189);
  ASSERT_TRUE(map.frame.has_value());
  EXPECT_NEAR(map.frame->resolution, 0.0254 / 96, 1e-15);
  EXPECT_FALSE(map.frame->resolution_measured);  // a plan may be drawn to a paper scale
  EXPECT_EQ(map.frame->origin_x, 0);
  EXPECT_EQ(map.frame->origin_y, 0);
  EXPECT_EQ(map.frame->origin_yaw, 0);
  EXPECT_EQ(map.frame->frame_id, "map");
  ASSERT_EQ(map.image.drawn_walls.size(), 1u);
  ExpectSegment(map.image.drawn_walls[0], 10 * 96 / 25.4 - 0.5, -0.5, 10 * 96 / 25.4 - 0.5,
                50 * 96 / 25.4 - 0.5);
}

TEST(SvgUnits, OtherUnitsAndAutomaticScale) {
  LoadedMap map = Load(Svg("", R"svg(width="4in" height="3pc")svg"));
  EXPECT_EQ(map.image.width, 384);
  EXPECT_EQ(map.image.height, 48);
  ASSERT_TRUE(map.frame.has_value());
  // 1 m is 3779.5 CSS px: the automatic scale fits 2000 px, 0.5 mm per pixel.
  map = Load(Svg("", R"svg(width="1m" height="50cm")svg"));
  EXPECT_EQ(map.image.width, 2000);
  EXPECT_EQ(map.image.height, 1000);
  ASSERT_TRUE(map.frame.has_value());
  EXPECT_NEAR(map.frame->resolution, 0.0005, 1e-15);
  EXPECT_FALSE(Load(Svg("", R"svg(width="100" height="100")svg")).frame.has_value());
  EXPECT_FALSE(Load(Svg("", R"svg(width="100px" height="100px")svg")).frame.has_value());
  EXPECT_FALSE(Load(Svg("", R"svg(width="100mm" height="100px")svg")).frame.has_value());
  // No width and height: the viewBox gives the size.
  map = Load(Svg("", R"svg(viewBox="0 0 64 32")svg"));
  EXPECT_EQ(map.image.width, 64);
  EXPECT_EQ(map.image.height, 32);
  EXPECT_FALSE(map.frame.has_value());
  // An explicit scale.
  proto::FormatOptions options = Options();
  options.set_svg_pixels_per_px(2.5);
  map = Load(Svg(R"svg(<line x1="10" y1="10" x2="20" y2="10" stroke="black"/>)svg"), options);
  EXPECT_EQ(map.image.width, 250);
  ExpectSegment(map.image.drawn_walls.at(0), 24.5, 24.5, 49.5, 24.5);
}

TEST(SvgUnits, ViewBoxScalesAndCentersUniformly) {
  const std::string line = R"svg(<line x1="1" y1="1" x2="2" y2="1" stroke="black"/>)svg";
  LoadedMap map = Load(Svg(line, R"svg(width="200" height="100" viewBox="0 0 20 10")svg"));
  ExpectSegment(map.image.drawn_walls.at(0), 9.5, 9.5, 19.5, 9.5);
  // Meet: scale 10, centered horizontally (50 px margin).
  map = Load(Svg(line, R"svg(width="200" height="100" viewBox="0 0 10 10")svg"));
  ExpectSegment(map.image.drawn_walls.at(0), 59.5, 9.5, 69.5, 9.5);
  // A viewBox origin shifts the drawing.
  map = Load(Svg(line, R"svg(width="100" height="100" viewBox="1 1 100 100")svg"));
  ExpectSegment(map.image.drawn_walls.at(0), -0.5, -0.5, 0.5, -0.5);
  map = Load(Svg(line, R"svg(width="200" height="100" viewBox="0 0 10 10" )svg"
                       R"svg(preserveAspectRatio="none")svg"));
  ExpectSegment(map.image.drawn_walls.at(0), 19.5, 9.5, 39.5, 9.5);
}

TEST(SvgRaster, FilledRectCoversExactlyItsPixels) {
  const LoadedMap map = Load(Svg(R"svg(<rect x="10" y="20" width="30" height="40"/>)svg"));
  ASSERT_EQ(map.image.pixels.size(), 100u * 100);
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 100; ++x) {
      const bool inside = x >= 10 && x < 40 && y >= 20 && y < 60;
      ASSERT_EQ(map.image.at(x, y), inside ? 0 : 255) << x << "," << y;
    }
  }
}

TEST(SvgRaster, EdgesOffThePixelGridAreAntialiasedByArea) {
  // Raster x from 9.75 to 19.75: pixel 10 is 3/4 covered, pixel 20 1/4; raster y from 20 to 30:
  // rows 20 and 30 half covered.
  const LoadedMap map = Load(Svg(R"svg(<rect x="10.25" y="20.5" width="10" height="10"/>)svg"));
  EXPECT_EQ(map.image.at(15, 25), 0);
  EXPECT_EQ(map.image.at(10, 25), 64);
  EXPECT_EQ(map.image.at(20, 25), 191);
  EXPECT_EQ(map.image.at(9, 25), 255);
  EXPECT_EQ(map.image.at(15, 20), 128);
  EXPECT_EQ(map.image.at(15, 30), 128);
  EXPECT_EQ(map.image.at(15, 31), 255);
  EXPECT_EQ(map.image.at(10, 20), 159);  // 3/8 covered: 255 * 5/8
}

TEST(SvgRaster, OpacityAndGrayBlend) {
  LoadedMap map = Load(Svg(R"svg(<rect width="50" height="100" fill-opacity="0.5"/>
      <g opacity="0.5"><rect x="50" width="50" height="50" style="fill:black"/></g>
      <rect x="50" y="50" width="50" height="50" fill="rgb(128,128,128)"/>)svg"));
  EXPECT_EQ(map.image.at(25, 50), 128);
  EXPECT_EQ(map.image.at(75, 25), 128);
  EXPECT_EQ(map.image.at(75, 75), 128);
  // Inkscape's 0.49803922 (127/255) opacity of black: 128, what the stages read as unknown.
  map = Load(Svg(R"svg(<rect width="100" height="100" style="fill:#000000;fill-opacity:0.49803922"/>
      <rect width="10" height="10" fill="#fff"/><rect x="10" width="10" height="10" fill="#f00"/>)svg"));
  EXPECT_EQ(map.image.at(50, 50), 128);
  EXPECT_EQ(map.image.at(5, 5), 255);
  EXPECT_EQ(map.image.at(15, 5), 76);  // 0.299 * 255
}

TEST(SvgRaster, ExteriorPathLeavesTheBuildingWhite) {
  // As in the Halmstad layouts: the page box with the building outline as a second subpath
  // of opposite orientation (nonzero: a hole), and the outline stroked.
  const LoadedMap map = Load(Svg(
      R"svg(<path style="fill:#000000;fill-opacity:0.49803922;stroke:none"
               d="M 0,0 V 100 H 100 V 0 Z m 20,20 h 60 l 0,30 -20,0 0,30 h -40 z"/>
         <path style="fill:none;stroke:#000000;stroke-width:2"
               d="m 20,20 h 60 l 0,30 -20,0 0,30 h -40 z"/>)svg"));
  EXPECT_EQ(map.image.at(5, 5), 128);
  EXPECT_EQ(map.image.at(95, 95), 128);
  EXPECT_EQ(map.image.at(90, 70), 128);  // outside the building's notch
  EXPECT_EQ(map.image.at(50, 50), 255);
  EXPECT_EQ(map.image.at(30, 70), 255);
  EXPECT_EQ(map.image.at(50, 20), 0);  // the stroked wall, 2 px over y = 19.5
  EXPECT_EQ(map.image.at(50, 19), 0);
  EXPECT_EQ(map.image.at(50, 18), 128);
  EXPECT_EQ(map.image.at(50, 21), 255);
  // The fill's edges: the page box and the outline; the stroke's: the outline again.
  EXPECT_EQ(map.image.drawn_walls.size(), 4u + 6 + 6);
}

TEST(SvgRaster, FillRules) {
  // Both subpaths clockwise: nonzero fills the inner square, even-odd leaves it empty.
  const std::string d = R"svg(d="M 10 10 H 90 V 90 H 10 Z M 30 30 H 70 V 70 H 30 Z")svg";
  EXPECT_EQ(Load(Svg("<path " + d + "/>")).image.at(50, 50), 0);
  const LoadedMap evenodd = Load(Svg("<path fill-rule=\"evenodd\" " + d + "/>"));
  EXPECT_EQ(evenodd.image.at(50, 50), 255);
  EXPECT_EQ(evenodd.image.at(20, 20), 0);
}

TEST(SvgRaster, StrokeWidthCapsAndJoins) {
  LoadedMap map = Load(Svg(R"svg(<path d="M 10 50.5 H 90" stroke="black" stroke-width="3"/>)svg"));
  EXPECT_EQ(CountPixels(map.image, 0), 80 * 3);  // rows 49..51, columns 10..89 (butt caps)
  for (int y : {49, 50, 51}) EXPECT_EQ(map.image.at(10, y), 0);
  EXPECT_EQ(map.image.at(9, 50), 255);
  EXPECT_EQ(map.image.at(50, 48), 255);
  map = Load(Svg(R"svg(<path d="M 10 50.5 H 90" stroke="black" stroke-width="3"
                     stroke-linecap="square"/>)svg"));
  // Square caps reach 1.5 px past the ends, to x = 8 and 91 (raster): half pixels there.
  EXPECT_EQ(CountPixels(map.image, 0), 82 * 3);
  EXPECT_EQ(CountPixels(map.image, 128), 2 * 3);
  EXPECT_EQ(map.image.at(8, 50), 128);
  EXPECT_EQ(map.image.at(91, 50), 128);
  // A miter join fills the outer corner; a bevel join cuts it.
  const std::string corner = R"svg(d="M 10 50 H 50 V 90" fill="none" stroke="black" )svg"
                             R"svg(stroke-width="10")svg";
  EXPECT_EQ(Load(Svg("<path " + corner + "/>")).image.at(54, 46), 0);
  EXPECT_EQ(Load(Svg("<path " + corner + " stroke-linejoin=\"bevel\"/>")).image.at(54, 46), 255);
  // Hairlines are at least one pixel wide.
  map = Load(Svg(R"svg(<line x1="0" y1="10.5" x2="100" y2="10.5" stroke="black"
                     stroke-width="0.1"/>)svg"));
  EXPECT_EQ(CountPixels(map.image, 0), 100);
}

TEST(SvgRaster, SameInputGivesTheSameOutput) {
  const std::string text = Svg(R"svg(<circle cx="50" cy="50" r="30" fill="gray" stroke="black"
      stroke-width="2.5" stroke-linejoin="round"/><path d="M 3 3 C 50 90 90 3 97 97" fill="none"
      stroke="black" stroke-linecap="round" stroke-opacity="0.7"/>)svg");
  const LoadedMap a = Load(text), b = Load(text);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  ASSERT_EQ(a.image.drawn_walls.size(), b.image.drawn_walls.size());
  for (size_t i = 0; i < a.image.drawn_walls.size(); ++i) {
    EXPECT_EQ(a.image.drawn_walls[i].a.x, b.image.drawn_walls[i].a.x);
    EXPECT_EQ(a.image.drawn_walls[i].b.y, b.image.drawn_walls[i].b.y);
  }
}

TEST(SvgHostile, BadXmlGivesTheLine) {
  ExpectRefused(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\">\n<g>\n"
      "<rect/>\n</svg>\n",
      "line 4");
  ExpectRefused("", "no root element");
  ExpectRefused("just text", "no root element");
}

TEST(SvgHostile, RootMustBeSvgWithASize) {
  ExpectRefused("<html><svg width=\"10\" height=\"10\"/></html>", "root element is <html>");
  ExpectRefused("<svg xmlns=\"http://example.com/other\" width=\"10\" height=\"10\"/>",
                "not an SVG");
  ExpectRefused(Svg("", ""), "neither width and height nor a viewBox");
  ExpectRefused(Svg("", R"svg(width="-10" height="10")svg"), "not positive");
  ExpectRefused(Svg("", R"svg(width="nan" height="10")svg"), "bad width");
  ExpectRefused(Svg("", R"svg(width="10" height="10" viewBox="0 0 0 10")svg"), "bad viewBox");
  ExpectRefused(Svg("", R"svg(width="10" height="10" viewBox="0 0 10")svg"), "bad viewBox");
  ExpectRefused(Svg("", R"svg(width="10furlongs" height="10")svg"), "bad width");
}

TEST(SvgHostile, RasterLimitsAreCheckedBeforeAllocating) {
  const auto start = std::chrono::steady_clock::now();
  ExpectRefused(Svg("", R"svg(width="1e9" height="1e9")svg"), "absurd");
  ExpectRefused(Svg("", R"svg(width="1e400" height="10")svg"), "bad width");
  proto::FormatOptions options = Options();
  options.set_svg_pixels_per_px(1);
  ExpectRefused(Svg("", R"svg(width="5000" height="10")svg"), "(formats.svg_max_side_px)", options);
  ExpectRefused(Svg("", R"svg(width="2000" height="2000")svg"), "(interpreter.max_pixels)",
                Options(), 1000000);
  ExpectRefused(Svg("", R"svg(width="100" height="5")svg"), "(formats.min_side_px)");
  // Automatic scale: a long thin drawing shrinks below the minimum side.
  ExpectRefused(Svg("", R"svg(width="1000000" height="100")svg"), "(formats.min_side_px)");
  EXPECT_LT(std::chrono::steady_clock::now() - start,
            std::chrono::seconds(1 * MAPALIGN_TEST_TIMEOUT_SCALE));
}

TEST(SvgHostile, DeepNestingIsRefusedWithoutRecursion) {
  std::string text = R"svg(<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">)svg";
  for (int i = 0; i < 100000; ++i) text += "<g>";
  text += "<rect width=\"1\" height=\"1\"/>";
  for (int i = 0; i < 100000; ++i) text += "</g>";
  text += "</svg>";
  ExpectRefused(text, "(formats.svg_max_depth)");
  // Exactly at the limit is fine: the root is depth 1, so 62 groups put the rect at 64.
  text = R"svg(<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">)svg";
  for (int i = 0; i < 62; ++i) text += "<g>";
  text += "<rect width=\"1\" height=\"1\"/>";
  for (int i = 0; i < 62; ++i) text += "</g>";
  EXPECT_EQ(Load(text + "</svg>").image.at(0, 0), 0);
}

TEST(SvgHostile, EntitiesAreNeverExpanded) {
  std::string doctype = "<?xml version=\"1.0\"?>\n<!DOCTYPE svg [\n <!ENTITY lol \"lol\">\n";
  for (int i = 1; i <= 9; ++i) {
    doctype += " <!ENTITY lol" + std::to_string(i) + " \"";
    for (int k = 0; k < 10; ++k) doctype += "&lol" + (i > 1 ? std::to_string(i - 1) : "") + ";";
    doctype += "\">\n";
  }
  doctype += " <!ENTITY ext SYSTEM \"file:///etc/passwd\">\n]>\n";
  const auto start = std::chrono::steady_clock::now();
  const LoadedMap map = Load(doctype + Svg(R"svg(<title>&lol9;&ext;</title>
      <rect id="&lol9;" width="10" height="10" fill="none"/>)svg"));
  EXPECT_EQ(CountPixels(map.image, 255), 100 * 100);
  EXPECT_LT(std::chrono::steady_clock::now() - start,
            std::chrono::seconds(1 * MAPALIGN_TEST_TIMEOUT_SCALE));
  // Used where a number belongs, the unexpanded reference is bad data.
  ExpectRefused(doctype + Svg(R"svg(<path d="M 0 0 L &lol9; 5" stroke="black"/>)svg"),
                "bad path data");
}

TEST(SvgHostile, NonFiniteCoordinatesAreRefusedNamingTheElement) {
  ExpectRefused(Svg("\n\n<path id=\"wall7\" d=\"M 0 0 L NaN 5\" stroke=\"black\"/>"),
                "<path id=\"wall7\"> at line 3: bad path data at character 8");
  ExpectRefused(Svg(R"svg(<rect x="nan" width="5" height="5"/>)svg"), "bad x");
  ExpectRefused(Svg(R"svg(<rect width="5" height="5" transform="scale(1e300)"/>)svg"),
                "too far outside");
  ExpectRefused(Svg(R"svg(<rect width="5" height="5" transform="scale(1e300) scale(1e300)"/>)svg"),
                "not finite");
  ExpectRefused(Svg(R"svg(<g transform="scale(1e200)"><g transform="scale(1e200)">
                       <rect width="5" height="5"/></g></g>)svg"),
                "not finite");
  ExpectRefused(Svg(R"svg(<rect width="5" height="5" transform="rotate(1"/>)svg"), "bad transform");
  ExpectRefused(Svg(R"svg(<polygon points="0,0 10,0 10"/>)svg"), "odd number");
  ExpectRefused(Svg(R"svg(<rect width="5" height="5" stroke="black" stroke-width="1e300"/>)svg"),
                "stroke-width");
}

TEST(SvgHostile, TenMillionSegmentsAreRefused) {
  std::string d = "M 0 0";
  d.reserve(40000010);
  for (int i = 0; i < 10000000; ++i) d += " 1 0";
  const auto start = std::chrono::steady_clock::now();
  ExpectRefused(Svg("<path d=\"" + d + "\" stroke=\"black\"/>"), "(formats.svg_max_segments)");
  EXPECT_LT(std::chrono::steady_clock::now() - start,
            std::chrono::seconds(10 * MAPALIGN_TEST_TIMEOUT_SCALE));
}

TEST(SvgHostile, TooManyElementsAreRefused) {
  proto::FormatOptions options = Options();
  options.set_svg_max_elements(10);
  std::string body;
  for (int i = 0; i < 11; ++i) body += "<rect width=\"1\" height=\"1\"/>";
  ExpectRefused(Svg(body), "(formats.svg_max_elements)", options);
  EXPECT_NO_THROW(Load(Svg(body.substr(body.size() / 11)), options));
}

TEST(SvgHostile, HugeArcsAndCurvesAreBounded) {
  const auto start = std::chrono::steady_clock::now();
  ExpectRefused(Svg(R"svg(<path d="M 0 0 A 1e300 1e300 0 1 1 10 0" stroke="black"/>)svg"),
                "too large");
  ExpectRefused(Svg(R"svg(<path d="M 0 0 A 1e9 1e9 0 1 1 10 0" stroke="black"/>)svg"), "");
  ExpectRefused(Svg(R"svg(<path d="M 0 0 C 1e15 1e15 -1e15 1e15 10 0" stroke="black"/>)svg"), "");
  ExpectRefused(Svg(R"svg(<circle r="1e12" stroke="black"/>)svg"), "");
  // Within the coordinate range but flattening into more pieces than allowed.
  proto::FormatOptions options = Options();
  options.set_svg_curve_tolerance_px(0.001);
  options.set_svg_max_segments(100);
  ExpectRefused(Svg(R"svg(<circle cx="50" cy="50" r="40" stroke="black"/>)svg"),
                "(formats.svg_max_segments)", options);
  EXPECT_LT(std::chrono::steady_clock::now() - start,
            std::chrono::seconds(2 * MAPALIGN_TEST_TIMEOUT_SCALE));
}

// The Halmstad layouts against Inkscape's PNG exports of them. The PNGs beside the SVGs are
// mirrored top to bottom (flipped after export: the SVGs have no transform that would do it, a
// shape at user y = 636..711 is at rows 874..949 of the PNG); the comparison undoes the flip.
std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

int Class(uint8_t gray) { return gray < 100 ? 0 : gray < 200 ? 1 : 2; }  // wall, dark, free

TEST(SvgHalmstad, RasterAgreesWithInkscapeExport) {
  const std::string dir = MAPALIGN_HALMSTAD_DIR;
  if (!std::ifstream(dir + "/gt.json")) GTEST_SKIP() << "no Halmstad data in " << dir;
  for (const std::string name : {"F5", "HIH", "KPT4A"}) {
    const std::string base = dir + "/maps/" + name + "/" + name + "_layout";
    const LoadedMap map = LoadSvg(base + ".svg", ReadFile(base + ".svg"), Options(), 50000000);
    const std::string png = ReadFile(base + ".png");
    const MapImage reference =
        DecodeImage(base + ".png", std::vector<uint8_t>(png.begin(), png.end()));
    ASSERT_EQ(map.image.width, 1585);
    ASSERT_EQ(map.image.height, 1585);
    ASSERT_EQ(reference.width, 1585);
    ASSERT_EQ(reference.height, 1585);
    EXPECT_FALSE(map.frame.has_value());
    const int h = reference.height;
    auto exported = [&](int x, int y) { return reference.at(x, h - 1 - y); };
    size_t mismatches = 0, wall_mismatches = 0, walls = 0;
    for (int y = 0; y < map.image.height; ++y) {
      for (int x = 0; x < map.image.width; ++x) {
        const int ours = Class(map.image.at(x, y)), theirs = Class(exported(x, y));
        mismatches += ours != theirs;
        walls += theirs == 0;
        wall_mismatches += (ours == 0) != (theirs == 0);
      }
    }
    const double fraction = double(mismatches) / map.image.pixels.size();
    std::cout << name << ": " << mismatches << " of " << map.image.pixels.size()
              << " pixels in another class (" << 100 * fraction
              << " %); wall (< 100) pixels: " << walls << " in the export, " << wall_mismatches
              << " differ\n";
    EXPECT_LT(fraction, 0.002) << name;
    EXPECT_EQ(map.image.at(5, 5), 128) << name;      // the exterior is gray
    EXPECT_EQ(map.image.at(792, 792), 255) << name;  // the building's middle is white

    // The drawn walls lie on the export's ink (within a pixel).
    size_t samples = 0, on_ink = 0;
    for (const Segment& s : map.image.drawn_walls) {
      const int n = std::max(1, static_cast<int>(std::hypot(s.b.x - s.a.x, s.b.y - s.a.y)));
      for (int k = 0; k <= n; ++k) {
        const long x = std::lround(s.a.x + (s.b.x - s.a.x) * k / n);
        const long y = std::lround(s.a.y + (s.b.y - s.a.y) * k / n);
        bool ink = false;
        for (long dy = -1; dy <= 1; ++dy) {
          for (long dx = -1; dx <= 1; ++dx) {
            if (x + dx >= 0 && y + dy >= 0 && x + dx < 1585 && y + dy < 1585) {
              ink |= exported(static_cast<int>(x + dx), static_cast<int>(y + dy)) < 200;
            }
          }
        }
        ++samples;
        on_ink += ink;
      }
    }
    std::cout << name << ": " << map.image.drawn_walls.size() << " drawn walls, "
              << 100.0 * on_ink / samples << " % of " << samples << " samples on ink\n";
    EXPECT_GT(double(on_ink) / samples, 0.99) << name;
  }
}

}  // namespace
}  // namespace mapalign
