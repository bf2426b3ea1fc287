// Plain types shared by every stage of mapalign. No DDS, CGAL or OpenCV types appear here:
// stages are pure functions of these types, so the same code runs in one process
// (`mapalign align`) or spread over DDS nodes.
//
// Coordinates are image pixels: x = column, y = row, origin at the top-left of the image as
// stored. A transform maps SOURCE pixels to DESTINATION pixels, [xd, yd, 1]^T = M [xs, ys, 1]^T.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace mapalign {

struct Point {
  double x = 0;
  double y = 0;
};

struct Segment {
  Point a;
  Point b;
};

// An 8-bit gray occupancy map: 255 = free, 0 = occupied, ~127 = unknown.
struct MapImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // row-major, width * height
  // A vector drawing (SVG) rasterized into `pixels` keeps the wall segments it draws, in pixel
  // coordinates: the interpreter takes its lines from them instead of detecting them in the
  // raster (as the paper does with drawings). Empty for raster maps.
  std::vector<Segment> drawn_walls;
  uint8_t at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
};

// A simple polygon with positive shoelace area (counter-clockwise in x-right, y-up terms,
// clockwise on screen); the closing vertex is not repeated.
using Polygon = std::vector<Point>;

// A region of the arrangement (a room, a corridor, or an occupied/unexplored area).
struct Face {
  Polygon polygon;
  // Islands inside the polygon (a block of rooms a corridor runs around, a pillar): outlines,
  // counter-clockwise, disjoint, inside `polygon`. They are not part of the face.
  std::vector<Polygon> holes;
  double area = 0;              // of the polygon minus its holes, pixels^2
  double occupancy = 0;         // fraction of its pixels that are occupied or unknown
  std::array<Point, 4> ombb{};  // oriented minimum bounding box, corners in polygon order
  Point center;                 // a representative point used for association
  double area_weight = 0;       // area / total area of all faces of the arrangement
  std::vector<int> neighbors;   // indices of faces sharing an edge, ascending
  // Sides of `ombb` (bit s: from ombb[s] to ombb[(s + 1) % 4]) along which the face ends where
  // the explored part of the map ends (a crop, a frontier) rather than at a wall: the room
  // goes on beyond them, so the box is shorter than the room across them.
  uint8_t open_sides = 0;
};

// How finely a map shows its rooms, for the scale a pair is read at (interpreter.upsampling,
// downsampling), in the pixels read: the median distance of its open space from walls and unknown
// space (clutter counted as open; 0 when none), and the pixels of the window read.
struct MapDetail {
  double open_space_median_px = 0;
  double read_pixels = 0;
};

// A map interpreted as regions: the pruned 2D arrangement of its wall lines.
struct Arrangement {
  int image_width = 0;
  int image_height = 0;
  std::vector<double> orientations_deg;  // dominant wall orientations found
  std::vector<Segment> lines;            // the detected wall lines, clipped
  std::vector<Segment> walls;            // arrangement edges kept after pruning
  std::vector<Face> faces;               // bounded faces, in a deterministic order
  std::vector<Point> wall_points;        // sampled wall pixels, for refinement/verification
  std::vector<Point> free_points;        // sampled open space away from anything seen there
  MapDetail detail;  // not on the wire: a pair's reading scale is chosen before its job is sent
};

// The most a map is upsampled and downsampled by (interpreter.upsampling, downsampling).
inline constexpr uint32_t kMaxUpsampling = 4;
inline constexpr uint32_t kMaxDownsampling = 8;

// A 2D affine transform, row-major 2x3: [a b tx; c d ty].
struct Transform {
  std::array<double, 6> m{1, 0, 0, 0, 1, 0};
  Point Apply(Point p) const {
    return {m[0] * p.x + m[1] * p.y + m[2], m[3] * p.x + m[4] * p.y + m[5]};
  }
};

Transform Compose(const Transform& outer, const Transform& inner);  // outer after inner

// Pixel x of a map to the centre of its block in the map made k x k times larger (each pixel a
// k x k block): k x + (k - 1) / 2. Its inverse maps a pixel of the larger map back.
Transform BlockScaling(double k);
bool Invert(const Transform& t, Transform* inverse);

// The similarity closest to an affine transform, in the terms users read.
struct Similarity {
  double scale = 1;
  double rotation_deg = 0;  // image axes, y down: positive = clockwise on screen
  double tx = 0;
  double ty = 0;
};
Similarity ToSimilarity(const Transform& t);
Transform FromSimilarity(const Similarity& s);

// How far apart two angles (degrees) are on a circle of `period_deg`: 360 for rotations, 180 for
// the orientations of undirected lines. In [0, period_deg / 2].
double AngleDistanceDeg(double a_deg, double b_deg, double period_deg = 360);

// Least-squares similarity (no reflection) mapping `from` onto `to`, 2+ correspondences
// (Umeyama). False when degenerate. Used by the hypothesizer and by refinement.
bool FitSimilarity(const std::vector<Point>& from, const std::vector<Point>& to, Transform* out);

// A candidate transform. `id` is stable: its position in the deterministic generation order,
// so that any split of the scoring work designates the same winner.
struct Hypothesis {
  uint32_t id = 0;
  Transform transform;
  int src_face = -1;
  int dst_face = -1;
};

struct MatchScore {
  uint32_t hypothesis_id = 0;
  double score = 0;
};

// Wall-clock time of each stage, milliseconds.
struct StageTimes {
  double interpret_src_ms = 0;
  double interpret_dst_ms = 0;
  double hypothesize_ms = 0;
  double score_ms = 0;
  double select_ms = 0;
  double total_ms = 0;
};

// What the confidence of an alignment is computed from (coordinator.h: Confidence): measures
// the method has anyway, each in [0, 1]. Kept in the result so that `mapalign eval` can fit
// and check the calibration.
struct ConfidenceFeatures {
  double quality = 0;         // the winner's selection quality: score^e x wall agreement both ways
  double score = 0;           // the winner's match score
  double runner_up = 0;       // the best distinct competitor's quality / the winner's (0: none)
  double wall_forward = 0;    // source wall points near a destination wall, of those inside it
  double wall_reverse = 0;    // destination wall points in explored source rooms near a source wall
  double inside = 0;          // source wall points that land inside the destination image
  double support = 0;         // scored hypotheses of the winner's answer, log-scaled to [0, 1]
  double faces = 0;           // the smaller face count, log-scaled to [0, 1]
  double conflict = 0;        // the winner's source open space on destination walls (fraction)
  double rival_conflict = 0;  // the same for the best distinct competitor (0: none)
  double reverse_conflict = 0;  // the destination's open space on the winner's source walls
  double dst_structure = 0;     // destination wall points on its kept walls (1: a plan's lines)
};

struct AlignmentResult {
  bool aligned = false;
  std::string reason;  // why not aligned
  // The best transform found, also when not aligned for low confidence (then `has_estimate`
  // says it is meaningful: for inspection, not for use).
  Transform transform;
  bool has_estimate = false;
  double confidence = 0;  // calibrated probability that `transform` is right
  ConfidenceFeatures features;
  double score = 0;            // match score of the chosen transform
  uint32_t hypothesis_id = 0;  // the hypothesis the chosen transform came from
  uint64_t hypotheses_generated = 0;
  uint64_t hypotheses_kept = 0;  // after rejection
  uint64_t hypotheses_scored = 0;
  uint32_t src_faces = 0;
  uint32_t dst_faces = 0;
  StageTimes times;
};

// What failed and where. The CLI maps `kind` to its exit code.
class Error : public std::runtime_error {
 public:
  enum class Kind { kUsage, kConfig, kInput, kInternal };
  Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

// Polygon helpers used by several stages.
double SignedArea(const Polygon& polygon);
bool Contains(const Polygon& polygon, Point p);  // boundary counts as inside
bool Contains(const Face& face, Point p);        // in its polygon, not in (or on) one of its holes
Point VertexMean(const Polygon& polygon);
Polygon TransformPolygon(const Polygon& polygon, const Transform& t);

// For processes that align many maps (eval, benchmarks, pipeline nodes): keep freed memory in
// the heap instead of returning it to the system. Interpreting a map touches tens of MB of
// image buffers, and on virtual machines faulting fresh pages in costs more than the image
// processing itself (measured: the distance image 76 ms cold, 11 ms warm).
void ReuseFreedMemory();

}  // namespace mapalign
