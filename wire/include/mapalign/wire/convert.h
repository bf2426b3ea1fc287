// The one conversion layer between the DDS wire types and the plain types of core.h and
// messages.h.
// Outgoing: *Out classes own the storage a sample points into (no copies of big buffers).
// Incoming: From* functions validate everything (finite numbers, index ranges, sizes within
// Limits) and return false with a reason; callers drop the sample with Drop().
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/formats.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"
#include "mapalign/wire/dds.h"
#include "mapalign/wire/messages.h"

namespace mapalign::wire {

struct Limits {
  uint64_t max_pixels = 50000000;
  uint32_t max_string = 4096;     // ids, error texts
  uint32_t max_config = 1 << 20;  // text-format options
  uint32_t max_faces = 200000;
  uint32_t max_polygon_vertices = 100000;
  uint32_t max_points = 20000000;  // lines, walls, wall points
  uint32_t max_batch = 2000000;    // hypotheses per batch
  uint32_t max_batch_count = 1000000;
  uint32_t max_capacity = 256;  // batches a scorer takes at once
};

// Logs a dropped sample (topic, why) and counts it, per topic and per reason (DropReason).
void Drop(const std::string& topic, const std::string& why);
uint64_t DroppedCount(const std::string& topic);
// The kind of fault a drop message names: the message with quoted ids, version hashes and
// numbers elided ("map 'a': size 0x0 is not positive" -> "map '*': size NxN is not positive"),
// so that counters stay few however many samples are bad.
std::string DropReason(const std::string& why);
// Every counter of this process, by topic then reason (at most kMaxDropReasons reasons; the
// rest count under "(other reasons)"); what mapalign/status publishes.
inline constexpr size_t kMaxDropReasons = 64;
std::vector<DropCounter> DropCounters();

// Time in ROS 2's split form.
struct RosTime {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};

// ---- maps
class MapOut {
 public:
  MapOut(const std::string& map_id, uint64_t version, const MapImage& map);  // deflates pixels
  MapOut(const MapOut&) = delete;
  MapOut& operator=(const MapOut&) = delete;
  const mapalign_wire_MapSample* sample() const { return &s_; }

 private:
  std::string id_;
  std::vector<uint8_t> encoded_;  // the pixels, deflated
  std::vector<mapalign_wire_Segment2> drawn_walls_;
  mapalign_wire_MapSample s_{};
};
// Also checks that the version is the content's (ContentVersion). When that is the only
// fault, `content_version` (if given) gets the content's version: a request naming the
// sample's version can never be served.
bool FromWire(const mapalign_wire_MapSample& s, const Limits& limits, MapImage* out,
              std::string* why, uint64_t* content_version = nullptr);

// ---- arrangements
class ArrangementOut {
 public:
  ArrangementOut(const ArrangementKey& key, const Arrangement& a, double interpret_ms);
  ArrangementOut(const ArrangementKey& key, const std::string& error);
  ArrangementOut(const ArrangementOut&) = delete;
  ArrangementOut& operator=(const ArrangementOut&) = delete;
  const mapalign_wire_ArrangementSample* sample() const { return &s_; }

 private:
  // The storage a PointSet sample borrows.
  struct Points {
    uint32_t count = 0;
    std::vector<uint8_t> deflated;
    std::vector<mapalign_wire_Point2> points;
  };
  static void Encode(const std::vector<mapalign::Point>& in, Points* out);
  void Point();
  std::string id_, error_;
  std::vector<double> orientations_;
  std::vector<mapalign_wire_Segment2> lines_, walls_;
  Points wall_points_, free_points_;
  std::vector<std::vector<mapalign_wire_Point2>> polygons_;
  std::vector<std::vector<std::vector<mapalign_wire_Point2>>> hole_points_;  // face, hole
  std::vector<std::vector<mapalign_wire_Ring>> holes_;
  std::vector<std::vector<int32_t>> neighbors_;
  std::vector<mapalign_wire_FaceWire> faces_;
  mapalign_wire_ArrangementSample s_{};
};
bool FromWire(const mapalign_wire_ArrangementSample& s, const Limits& limits, ArrangementIn* out,
              std::string* why);
// The key fields alone (what an invalid sample, an instance state change, carries).
bool KeyFromWire(const mapalign_wire_ArrangementSample& s, const Limits& limits,
                 ArrangementKey* out, std::string* why);

// ---- requests
class RequestOut {
 public:
  explicit RequestOut(const Request& r);
  RequestOut(const RequestOut&) = delete;
  RequestOut& operator=(const RequestOut&) = delete;
  const mapalign_wire_AlignmentRequest* sample() const { return &s_; }

 private:
  Request r_;
  mapalign_wire_AlignmentRequest s_{};
};
bool FromWire(const mapalign_wire_AlignmentRequest& s, const Limits& limits, Request* out,
              std::string* why);

// ---- hypothesis batches (round 0 = generated set; 1, 2 = scoring work; 3 = refinement work)
class BatchOut {
 public:
  explicit BatchOut(const Batch& b);
  BatchOut(const BatchOut&) = delete;
  BatchOut& operator=(const BatchOut&) = delete;
  const mapalign_wire_HypothesisBatch* sample() const { return &s_; }

 private:
  Batch b_;
  std::vector<uint32_t> ids_;
  std::vector<double> matrices_;
  std::vector<int32_t> src_faces_, dst_faces_;
  std::vector<double> start_scores_;
  mapalign_wire_HypothesisBatch s_{};
};
bool FromWire(const mapalign_wire_HypothesisBatch& s, const Limits& limits, Batch* out,
              std::string* why);

// ---- scores (round 3: refined candidates)
class ScoresOut {
 public:
  explicit ScoresOut(const Scores& s);
  ScoresOut(const ScoresOut&) = delete;
  ScoresOut& operator=(const ScoresOut&) = delete;
  const mapalign_wire_ScoreBatch* sample() const { return &s_; }

 private:
  Scores sc_;
  std::vector<uint32_t> ids_;
  std::vector<double> values_, matrices_, qualities_, conflicts_;
  mapalign_wire_ScoreBatch s_{};
};
bool FromWire(const mapalign_wire_ScoreBatch& s, const Limits& limits, Scores* out,
              std::string* why);

// ---- results
class ResultOut {
 public:
  explicit ResultOut(const Result& r);
  ResultOut(const ResultOut&) = delete;
  ResultOut& operator=(const ResultOut&) = delete;
  const mapalign_wire_AlignmentResultSample* sample() const { return &s_; }

 private:
  Result r_;
  mapalign_wire_AlignmentResultSample s_{};
};
bool FromWire(const mapalign_wire_AlignmentResultSample& s, const Limits& limits, Result* out,
              std::string* why);

// ---- scorers
class ScorerOut {
 public:
  explicit ScorerOut(const ScorerInfo& info);
  ScorerOut(const ScorerOut&) = delete;
  ScorerOut& operator=(const ScorerOut&) = delete;
  const mapalign_wire_ScorerStatus* sample() const { return &s_; }

 private:
  ScorerInfo i_;
  mapalign_wire_ScorerStatus s_{};
};
bool FromWire(const mapalign_wire_ScorerStatus& s, const Limits& limits, ScorerInfo* out,
              std::string* why);

// ---- node status (mapalign/status; see status.h for the publisher every node runs)
class NodeStatusOut {
 public:
  explicit NodeStatusOut(const NodeStatusRecord& r);
  NodeStatusOut(const NodeStatusOut&) = delete;
  NodeStatusOut& operator=(const NodeStatusOut&) = delete;
  const mapalign_wire_NodeStatus* sample() const { return &s_; }

 private:
  NodeStatusRecord r_;
  std::vector<mapalign_wire_JobAge> jobs_;
  std::vector<mapalign_wire_DropCount> drops_;
  mapalign_wire_NodeStatus s_{};
};
bool FromWire(const mapalign_wire_NodeStatus& s, const Limits& limits, NodeStatusRecord* out,
              std::string* why);

// ---- ROS 2 occupancy grids (nav_msgs/msg/OccupancyGrid, rt/<ns>/map)
class OccupancyGridOut {
 public:
  OccupancyGridOut(const OccupancyGrid& grid, RosTime stamp);  // borrows the cells
  OccupancyGridOut(const OccupancyGridOut&) = delete;
  OccupancyGridOut& operator=(const OccupancyGridOut&) = delete;
  const nav_msgs_msg_dds__OccupancyGrid_* sample() const { return &s_; }

 private:
  std::string frame_id_;
  nav_msgs_msg_dds__OccupancyGrid_ s_{};
};
// The grid, its frame from header.frame_id and info (origin yaw from the quaternion, which must
// be a turn about z); `stamp` gets header.stamp. False with the reason when the sizes disagree,
// a number is not finite, the resolution is not positive or the orientation is not planar.
bool FromWire(const nav_msgs_msg_dds__OccupancyGrid_& s, const Limits& limits, OccupancyGrid* out,
              RosTime* stamp, std::string* why);

// ---- robot maps (mapalign/robot_maps: `mapalign publish`)
struct RobotMapIn {
  std::string robot;
  uint64_t version = 0;
  RosTime stamp;
  MapImage image;
  std::optional<MapFrame> frame;  // when resolution > 0
};
class RobotMapOut {
 public:
  RobotMapOut(const std::string& robot, const MapImage& image, const std::optional<MapFrame>& frame,
              RosTime stamp);  // deflates the pixels
  RobotMapOut(const RobotMapOut&) = delete;
  RobotMapOut& operator=(const RobotMapOut&) = delete;
  const mapalign_wire_RobotMapSample* sample() const { return &s_; }

 private:
  std::string robot_, frame_id_;
  std::vector<uint8_t> encoded_;
  mapalign_wire_RobotMapSample s_{};
};
// Also checks the version against the pixels and the frame's numbers.
bool FromWire(const mapalign_wire_RobotMapSample& s, const Limits& limits, RobotMapIn* out,
              std::string* why);

// ---- placements (mapalign/placements)
struct PlacementRecord {
  std::string robot;
  uint64_t version = 0;
  RosTime stamp;
  std::string status;
  bool stale = false;
  std::string frame, frame_id;
  Transform matrix;                 // robot px -> frame px
  std::optional<Transform> metric;  // robot metres -> frame metres
  double score = 0;
  double confidence = 0;
  std::string reason;
};
class PlacementOut {
 public:
  explicit PlacementOut(const PlacementRecord& p);
  PlacementOut(const PlacementOut&) = delete;
  PlacementOut& operator=(const PlacementOut&) = delete;
  const mapalign_wire_PlacementSample* sample() const { return &s_; }

 private:
  PlacementRecord p_;
  mapalign_wire_PlacementSample s_{};
};
bool FromWire(const mapalign_wire_PlacementSample& s, const Limits& limits, PlacementRecord* out,
              std::string* why);

}  // namespace mapalign::wire
