// The fleet: robots stream maps that keep growing; the fleet keeps every robot placed in one
// frame (a reference map, or a common frame built from pairwise alignments) and merges the
// placed maps. Plain types and a clock passed in (seconds, any monotonic origin): no DDS here,
// so the goal logic is unit-tested without processes; the node (fleet_main.cpp) only moves
// samples in and out.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/formats.h"

namespace mapalign::fleet {

// The name of the reference map in jobs and placements (robot ids are never empty and never
// start with '@').
inline const std::string kReference = "@reference";

struct FleetOptions {
  double min_interval_s = 2;   // a robot is re-aligned at most this often
  double min_change = 0.002;   // ... and only when this fraction of its cells changed
  double job_timeout_s = 30;   // a job without result after this is given up (retried)
  double stale_after_s = 10;   // a robot whose writer vanished this long ago is stale
  uint32_t max_in_flight = 4;  // jobs outstanding at once over the whole fleet
  // A job still unanswered after lost_factor times the longest duration of the recent answered
  // jobs (and at least min_interval_s) is presumed lost: the pipeline can drop a job (a stage
  // waiting for an arrangement nobody sends again), and a lost job held its robot, and one of
  // the max_in_flight places, for the whole job_timeout_s; a few lost at once stalled the
  // fleet. A presumed-lost job holds neither; its result, should it still come, counts unless
  // a later job of the same alignment answered first. Relative to what jobs take, because that
  // depends on the machine and its load. At most 2 x max_in_flight jobs are presumed lost at a
  // time, so the pipeline holds at most 3 x max_in_flight of the fleet's jobs (no queue grows
  // even when slow jobs are taken for lost); beyond that they wait for their timeout. 0: never.
  double lost_factor = 4;
  bool pairwise = false;  // also align robots to each other (needed without reference)
  // Pairwise: two paths between the same maps agree when their transforms move the corners of
  // the source map by at most this RMS (destination pixels); an edge on a cycle that does not
  // agree is rejected (the least confident edge of the cycle).
  double cycle_tolerance_px = 20;
  // Reference mode: an answer below this confidence is not published on its own. It waits
  // until the answer for a later version of the robot's map agrees with it (within
  // cycle_tolerance_px, compared in the robot's own frame), or until confirm_after_s have
  // passed with nothing newer of the robot to align (a robot that stopped exploring, a static
  // map). A wrong alignment of a partly explored map rests on a coincidence of the walls seen
  // so far, which the next version's walls usually break; a right one repeats. Until then the
  // robot keeps its last placement. 0: every ok answer is published at once.
  double confirm_below = 0.99;
  double confirm_after_s = 15;
};

// One version of a robot's map as the fleet holds it.
struct RobotMap {
  std::string robot;     // its id: the ROS 2 namespace, or `mapalign publish --robot ID`
  uint64_t version = 0;  // content hash of the map
  double stamp_s = 0;    // the map's own stamp (ROS header.stamp), 0 when it has none
  int width = 0;         // raster size, pixels
  int height = 0;
  // This version's pixels -> the robot's own persistent frame (meters, for a grid with a
  // frame; identity for a plain image, whose pixels are then taken to stay put from version to
  // version). Answers for two versions are compared in this frame: a SLAM grid that grew may
  // have moved its origin.
  Transform to_own_frame;
};

// An alignment the fleet wants from the pipeline: source map -> destination map.
struct Job {
  std::string job_id;  // unique: names source and destination versions and a sequence number
  std::string src;     // robot id
  uint64_t src_version = 0;
  std::string dst;  // robot id, or kReference
  uint64_t dst_version = 0;
};

// What came back for a job.
struct JobResult {
  std::string job_id;
  bool aligned = false;  // false: no alignment, error or timeout
  Transform transform;   // source px -> destination px (when aligned)
  double score = 0;
  double confidence = 0;  // probability that transform is right (when aligned)
  std::string reason;     // why not aligned
  // The pipeline gave up at the job's deadline: nothing learnt about the maps, so the job is
  // treated as one that timed out here (retried), not as an answer.
  bool timed_out = false;
};

// Where a robot's map sits: the latest answer for it.
struct Placement {
  std::string robot;
  // The map version this placement answers ("pending", "unconnected" and the common frame's
  // own robot: the newest version received; pairwise "ok": the version the edge attaching the
  // robot aligned).
  uint64_t version = 0;
  double stamp_s = 0;  // that version's stamp
  // "ok" (placed), "pending" (no answer yet), "no_alignment", "unconnected" (pairwise: no
  // accepted path to the common frame).
  std::string status = "pending";
  bool stale = false;  // the robot's writer vanished (the last placement is kept)
  std::string frame;   // kReference, or the robot whose map is the common frame (pairwise)
  Transform to_frame;  // robot px -> frame px (when status == "ok")
  double score = 0;    // the score of the alignment(s) the placement rests on (the smallest)
  // The probability that the placement is right: its alignment's confidence, or the product
  // of the confidences of the alignments along its path (pairwise).
  double confidence = 0;
  std::string reason;
  bool operator==(const Placement& o) const;
};

class FleetTracker {
 public:
  // `reference`: the reference map's version and size, when there is one (pairwise then adds
  // robot-robot edges that can place robots whose own alignment to the reference failed).
  // Throws Error(kUsage) without a reference unless options.pairwise.
  FleetTracker(const FleetOptions& options, std::optional<RobotMap> reference);

  // A robot's map, new or a new version. `changed_fraction`: fraction of cells that differ
  // from the version last aligned (1 for the first version). The newest version supersedes
  // older ones that wait: only the newest of a robot is ever started. Throws Error(kInput) for
  // an empty id or one starting with '@'.
  void OnMap(const RobotMap& map, double changed_fraction, double now_s);
  // The robot's writer vanished: its placement is kept and marked stale.
  void OnRobotGone(const std::string& robot, double now_s);
  // A writer of the robot is back: the mark goes (OnMap clears it too, but a robot back with
  // the map the fleet has gets no OnMap).
  void OnRobotBack(const std::string& robot, double now_s);

  // The jobs to send now, at most max_in_flight outstanding (not counting those presumed lost),
  // at most one per robot (pairwise: per pair), robots that waited longest first (no robot
  // starves under load).
  std::vector<Job> JobsToStart(double now_s);
  // The robots JobsToStart would look at first now, were their newest maps known: those of the
  // alignments next in line (robots that waited longest first) for the places free, counting
  // an alignment whose robot has a map in `waiting` (received, not yet passed to OnMap) as if
  // that map changed enough. Decoding a map costs more than aligning waits for under overload
  // (64 robots a second, each aligned every few tens of seconds): the node passes a robot's
  // newest map to OnMap when the robot is in line, and only keeps the others.
  std::vector<std::string> RobotsInLine(double now_s, const std::set<std::string>& waiting) const;
  // A result; one for a job the tracker no longer knows (timed out, or a duplicate) is ignored.
  void OnResult(const JobResult& result, double now_s);
  // Gives up on jobs past their timeout (their robots become eligible again, unless the job was
  // presumed lost already); returns them.
  std::vector<Job> ExpireJobs(double now_s);
  // Presumes lost the jobs unanswered for too long (FleetOptions::lost_factor): their robots
  // become eligible again; returns the jobs newly presumed lost (they stay outstanding until
  // they answer or time out).
  std::vector<Job> PresumeLost(double now_s);
  // Publishes the answers that waited confirm_after_s for confirmation (FleetOptions::
  // confirm_below) while nothing newer of their robot was in flight or waiting to be aligned.
  void ReleaseUnconfirmed(double now_s);

  // The latest placement of every robot known, sorted by robot id.
  std::vector<Placement> Placements() const;
  // The placements that changed since the last call (what to publish).
  std::vector<Placement> TakeChangedPlacements();
  // Jobs outstanding, presumed lost or not; of them, presumed lost.
  size_t jobs_in_flight() const;
  size_t jobs_presumed_lost() const;

 private:
  // One alignment the tracker keeps up to date: a robot against the reference (src = robot,
  // dst = kReference), or, pairwise, two robots (src < dst). Its latest answer is the edge.
  struct Unit {
    std::string src, dst;
    bool started = false;  // a job was ever started (last_start_s is meaningful)
    double last_start_s = 0;
    double change = 0;            // the largest changed_fraction of src or dst since the last start
    bool in_flight = false;       // a job not presumed lost is outstanding
    bool answered = false;        // a result came back (done_*, ok, ... are meaningful)
    uint64_t answered_seq = 0;    // the sequence number of the job that answered last
    RobotMap done_src, done_dst;  // the versions the latest answer aligned
    bool ok = false;
    Transform transform;  // src px -> dst px
    double score = 0;
    double confidence = 0;
    std::string reason;
  };
  using UnitKey = std::pair<std::string, std::string>;
  struct InFlight {
    Job job;
    UnitKey unit;
    double started_s = 0;
    double change = 0;  // the unit's change when started (given back when the job expires)
    RobotMap src, dst;
    bool lost = false;  // presumed lost: no longer holds its unit or a place
  };
  struct Robot {
    RobotMap map;  // the newest version
    bool stale = false;
    // Reference mode: the latest placement, and the last "ok" one (kept when a newer version
    // fails to align).
    Placement placement;
    // An ok answer and the map version it answers.
    struct Answer {
      Placement placement;
      RobotMap map;
    };
    std::optional<Answer> last_ok;
    // The latest ok answer not published (below confirm_below, not confirmed yet), and when it
    // came.
    std::optional<Answer> unconfirmed;
    double unconfirmed_since_s = 0;
  };

  // The answered jobs whose durations lost_factor compares with: a few rounds of max_in_flight
  // jobs, so that the bar follows the machine's load within seconds.
  static constexpr size_t kRecentPerPlace = 4;
  // Presumed-lost jobs outstanding per place (FleetOptions::lost_factor): a pipeline that drops
  // jobs drops them in bursts (four at once seen, and a fifth within the 30 s timeout).
  static constexpr size_t kLostPerPlace = 2;

  static Unit NewUnit(const std::string& src, const std::string& dst);
  const RobotMap& MapOf(const std::string& id) const;
  bool Eligible(const Unit& unit, double now_s) const;
  std::vector<Placement> GraphPlacements() const;
  bool Confirmed(const Robot& robot, const Robot::Answer& answer) const;

  FleetOptions options_;
  std::optional<RobotMap> reference_;
  std::map<std::string, Robot> robots_;
  std::map<UnitKey, Unit> units_;
  std::map<uint64_t, InFlight> jobs_;        // by sequence number: the order they were started
  std::map<std::string, uint64_t> job_seq_;  // job id -> sequence number
  uint64_t next_seq_ = 1;
  std::map<std::string, Placement> taken_;  // what TakeChangedPlacements returned last
  std::deque<double> recent_durations_;     // of the latest answered jobs, seconds
};

// Fraction of pixels that differ between two versions of a map (1 when the sizes differ).
double ChangedFraction(const MapImage& a, const MapImage& b);

// Merged map: every placed map drawn into the frame's pixels (the frame map's raster grown to
// hold them all). A cell is occupied if any map says occupied, else free if any says free,
// else unknown. `origin_shift` gets the merged raster's pixel (0, 0) in frame pixels, so frame
// px -> merged px is a translation by -origin_shift.
struct PlacedMap {
  const MapImage* image = nullptr;
  Transform to_frame;  // its px -> frame px
};
// `max_margin`: the merged raster reaches at most this many frame widths (heights) beyond the
// frame's raster on each side (0: the frame's raster itself, e.g. a floor plan's).
MapImage MergePlaced(const std::vector<PlacedMap>& maps, int frame_width, int frame_height,
                     Point* origin_shift, double max_margin = 1e9);
// The metric frame of the merged raster, given the frame map's own (same resolution and yaw,
// origin moved to the merged raster's lower-left corner).
MapFrame MergedFrame(const MapFrame& frame, int frame_height, const Point& origin_shift,
                     int merged_height);

}  // namespace mapalign::fleet
