// mapalign-fleet: keeps every robot of a fleet placed in one frame. Robots are discovered, not
// listed: every writer of a topic matching --pattern (default rt/*/map) with the ROS 2
// OccupancyGrid type is read (robot id = its namespace), and so is mapalign/robot_maps
// (`mapalign publish`). Each robot's newest map goes to the pipeline as an alignment job (to
// the reference, or pairwise); FleetTracker (fleet.h) decides what to align when and where each
// robot is. Published: mapalign/placements (latest per robot), rt/tf_static (reference frame ->
// <robot>/map, the ROS 2 way) and the merged map on rt/map_merged.
#include <fnmatch.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "mapalign/fleet.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/status.h"

namespace mapalign::wire {
namespace {

constexpr const char* kOccupancyGridType = "nav_msgs::msg::dds_::OccupancyGrid_";
constexpr double kDefaultResolution = 0.05;  // merged map of maps without a metric frame
constexpr size_t kVersionsKept = 4;          // per robot, besides the placed one
// The merged map takes at most this share of the node's time: merging warps every placed map
// (64 robots: most of a second), and while the node merges it starts no job, so a fixed
// merge-period let a large fleet's merged map take the pipeline's turns.
constexpr double kMergeShare = 0.1;

std::string MapIdOf(const std::string& robot) {
  return robot == fleet::kReference ? robot : "robot:" + robot;
}

// The robot of a ROS 2 map topic: what the pattern's '*' stands for ("rt/robot1/map" ->
// "robot1"), i.e. the topic without the pattern's fixed head and tail.
std::string RobotOfTopic(const std::string& topic, const std::string& pattern) {
  const size_t star = pattern.find('*');
  if (star == std::string::npos) return topic;
  const std::string head = pattern.substr(0, star), tail = pattern.substr(star + 1);
  if (topic.size() < head.size() + tail.size()) return topic;
  return topic.substr(head.size(), topic.size() - head.size() - tail.size());
}

double Seconds(RosTime t) { return t.sec + t.nanosec * 1e-9; }

// The inverse of Seconds, range-checked before the casts: a robot's stamp is network input (a
// nanosec field beyond 1e9 takes the seconds past INT32_MAX), clamped to what RosTime holds.
RosTime StampOf(double s) {
  constexpr double kMin = std::numeric_limits<int32_t>::min(),
                   kMax = std::numeric_limits<int32_t>::max();
  if (!(s >= kMin)) return {std::numeric_limits<int32_t>::min(), 0};
  if (!(s < kMax)) return {std::numeric_limits<int32_t>::max(), 0};
  const double whole = std::floor(s);
  const double nanos = std::min(999999999.0, std::max(0.0, (s - whole) * 1e9));
  return {static_cast<int32_t>(whole), static_cast<uint32_t>(nanos)};
}

struct HeldMap {
  MapImage image;
  std::optional<MapFrame> frame;
  RosTime stamp;
  uint64_t version = 0;
  uint64_t published_version = 0;  // the version last sent on mapalign/maps
  MapImage aligned;                // the version last started, for the change measure
  MapDetail detail;                // of `version` when detail_version is it (DetailOfCurrent)
  uint64_t detail_version = 0;
  // The versions sent to the pipeline, by version: a placement answers one of them, and a
  // SLAM grid that grew may have moved its origin since, so the placement's own raster and
  // frame are what its transform applies to. Bounded: the newest few and the placed one.
  struct Version {
    MapImage image;
    std::optional<MapFrame> frame;
  };
  std::map<uint64_t, Version> sent;
  std::deque<uint64_t> sent_order;
  uint64_t placed_version = 0;
  void Remember(uint64_t v) {
    if (sent.count(v)) return;
    sent[v] = {image, frame};
    sent_order.push_back(v);
    while (sent_order.size() > kVersionsKept) {
      const auto old = std::find_if(sent_order.begin(), sent_order.end(),
                                    [&](uint64_t x) { return x != placed_version; });
      sent.erase(*old);
      sent_order.erase(old);
    }
  }
  // The raster and frame of `v` (the newest when `v` was not sent).
  const MapImage& ImageOf(uint64_t v) const {
    const auto it = sent.find(v);
    return it != sent.end() ? it->second.image : image;
  }
  const std::optional<MapFrame>& FrameOf(uint64_t v) const {
    const auto it = sent.find(v);
    return it != sent.end() ? it->second.frame : frame;
  }
};

struct RosRobot {
  std::string robot;
  std::unique_ptr<Topic> topic;
  std::unique_ptr<Reader> reader;
};

// The options its jobs carry: its own, without its credentials directory.
std::string JobConfig(proto::AlignOptions options) {
  options.clear_security();
  return OptionsToText(options);
}

class FleetNode {
 public:
  FleetNode(const Args& args)
      : options_(NodeOptions(args)),
        pattern_(args.Get("pattern", "rt/*/map")),
        participant_(args.GetInt("domain", 0)),
        maps_topic_(participant_, &mapalign_wire_MapSample_desc, kMapsTopic),
        requests_topic_(participant_, &mapalign_wire_AlignmentRequest_desc, kRequestsTopic),
        results_topic_(participant_, &mapalign_wire_AlignmentResultSample_desc, kResultsTopic),
        robot_maps_topic_(participant_, &mapalign_wire_RobotMapSample_desc, kRobotMapsTopic),
        placements_topic_(participant_, &mapalign_wire_PlacementSample_desc, kPlacementsTopic),
        tf_topic_(participant_, &tf2_msgs_msg_dds__TFMessage__desc, kRosTfStaticTopic),
        merged_topic_(participant_, &nav_msgs_msg_dds__OccupancyGrid__desc,
                      args.Get("merged-topic", kRosMergedMapTopic)),
        maps_(maps_topic_),
        requests_(requests_topic_),
        placements_(placements_topic_),
        tf_(tf_topic_),
        merged_(merged_topic_),
        results_(results_topic_),
        robot_maps_(robot_maps_topic_),
        publications_(Check(dds_create_reader(participant_.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION,
                                              nullptr, nullptr),
                            "reading DCPSPublication")),
        job_prefix_(JobPrefix()),
        merge_period_s_(std::stod(args.Get("merge-period", "2"))),
        tracker_(TrackerOptions(args), LoadReference(args.Get("reference", ""))),
        status_(participant_, "fleet", options_) {
    limits_.max_pixels = options_.interpreter().max_pixels();
    job_timeout_s_ = TrackerOptions(args).job_timeout_s;
    // The loop sleeps in the wait set until one of these has data or 50 ms pass. With nothing
    // attached (no ROS robot discovered yet) the wait returned at once: the idle node spun on
    // a whole core, in the same CPU share as the pipeline it feeds.
    waitset_.Attach(results_);
    waitset_.Attach(robot_maps_);
    if (!reference_ && !TrackerOptions(args).pairwise) {
      throw Error(Error::Kind::kUsage, "the fleet needs --reference MAP or --pairwise true");
    }
  }

  ~FleetNode() { dds_delete(publications_); }

  void Run() {
    Log(std::string("ready; robots: topics matching ") + pattern_ + " and " + kRobotMapsTopic +
        (reference_ ? "; reference " + reference_path_ : "; pairwise, no reference"));
    while (!StopRequested()) {
      waitset_.Wait(50);
      const double now = NowMs() / 1000;
      Discover(now);
      TakeRobotMaps(now);
      TakeResults(now);
      for (const fleet::Job& job : tracker_.ExpireJobs(now)) {
        Log("job " + job.job_id + " timed out: " + job.src + " will be aligned again");
        Forget(job_prefix_ + job.job_id);
        Unsent(job);
      }
      for (const fleet::Job& job : tracker_.PresumeLost(now)) {
        Log("job " + job.job_id + " presumed lost (unanswered far longer than the recent jobs): " +
            job.src + " will be aligned again; its result still counts if it comes");
        Unsent(job);
      }
      DecodeRobotsInLine(now);
      for (const fleet::Job& job : tracker_.JobsToStart(now)) Start(job);
      tracker_.ReleaseUnconfirmed(now);
      PublishPlacements(now);
      std::vector<std::pair<std::string, double>> starts;
      for (const auto& [job, start] : job_start_ms_) starts.emplace_back(job, start);
      status_.SetJobs(jobs_.size(), std::move(starts));
    }
    Log("stopping");
  }

 private:
  static std::string JobPrefix() {
    char host[128] = {0};
    gethostname(host, sizeof host - 1);
    return std::string(host) + ":" + std::to_string(getpid()) + ":";
  }

  static fleet::FleetOptions TrackerOptions(const Args& args) {
    fleet::FleetOptions o;
    o.min_interval_s = std::stod(args.Get("min-interval", "2"));
    o.min_change = std::stod(args.Get("min-change", "0.002"));
    o.job_timeout_s = std::stod(args.Get("job-timeout", "30"));
    o.max_in_flight = static_cast<uint32_t>(args.GetInt("max-in-flight", 4));
    o.lost_factor = std::stod(args.Get("lost-factor", "4"));
    o.confirm_below = std::stod(args.Get("confirm-below", "0.99"));
    o.confirm_after_s = std::stod(args.Get("confirm-after", "15"));
    const std::string pairwise = args.Get("pairwise", "false");
    if (pairwise != "true" && pairwise != "false") {
      throw Error(Error::Kind::kUsage, "--pairwise takes true or false, got '" + pairwise + "'");
    }
    o.pairwise = pairwise == "true";
    // Upper bounds too: the job timeout becomes a uint32 of milliseconds.
    if (!(o.min_interval_s >= 0 && o.min_interval_s <= 86400) ||
        !(o.min_change >= 0 && o.min_change <= 1) ||
        !(o.job_timeout_s >= 0.001 && o.job_timeout_s <= 86400) || o.max_in_flight < 1 ||
        o.max_in_flight > 256 || !(o.lost_factor >= 0 && o.lost_factor <= 1e6) ||
        !(o.confirm_below >= 0 && o.confirm_below <= 1) ||
        !(o.confirm_after_s >= 0 && o.confirm_after_s <= 86400)) {
      throw Error(Error::Kind::kUsage,
                  "--min-interval in [0, 86400], --min-change in [0, 1], --job-timeout in "
                  "[0.001, 86400], --max-in-flight in [1, 256], --lost-factor in [0, 1e6], "
                  "--confirm-below in [0, 1], --confirm-after in [0, 86400]");
    }
    return o;
  }

  std::optional<fleet::RobotMap> LoadReference(const std::string& path) {
    if (path.empty()) return std::nullopt;
    reference_path_ = path;
    LoadedMap loaded = LoadMapFile(path, options_);
    HeldMap held;
    held.frame = loaded.frame;
    held.image = std::move(loaded.image);
    held.version = ContentVersion(held.image);
    reference_ = std::move(held);
    fleet::RobotMap r;
    r.robot = fleet::kReference;
    r.version = reference_->version;
    r.width = reference_->image.width;
    r.height = reference_->image.height;
    return r;
  }

  // New matching ROS 2 map topics get a reader. Whether a robot still has a writer is its map
  // reader's to say (WriterSeen), not DCPSPublication's: that is another reader, taken before
  // the maps, so a publisher that wrote and left within one turn of the loop was gone before
  // its map came (the map then cleared the mark for good).
  void Discover(double now) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    for (;;) {
      const int n = dds_take(publications_, samples, infos, 16, 16);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        const auto* p = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        if (!infos[i].valid_data) continue;
        if (p->topic_name == nullptr || p->type_name == nullptr) continue;
        const std::string topic = p->topic_name, type = p->type_name;
        if (fnmatch(pattern_.c_str(), topic.c_str(), 0) != 0) continue;
        if (type != kOccupancyGridType) {
          Drop(topic, "type " + type + " is not " + kOccupancyGridType + "; not read");
          continue;
        }
        RosRobot& robot = ros_robots_[topic];
        if (robot.reader) continue;
        robot.robot = RobotOfTopic(topic, pattern_);
        robot.topic =
            std::make_unique<Topic>(participant_, &nav_msgs_msg_dds__OccupancyGrid__desc, topic);
        robot.reader = std::make_unique<Reader>(*robot.topic);
        waitset_.Attach(*robot.reader);
        Log("robot " + robot.robot + " discovered on " + topic);
      }
      dds_return_loan(publications_, samples, n);
      if (n < 16) break;
    }
    for (auto& [topic, robot] : ros_robots_) {
      robot.reader->TakeEach<nav_msgs_msg_dds__OccupancyGrid_>(
          [&](const auto& s, const auto& info) {
            const bool alive = info.instance_state == DDS_IST_ALIVE;
            RawGrid raw;
            std::string why;
            if (!info.valid_data) {
              // No map: the topic's last writer is gone.
            } else if (!FromWire(s, limits_, &raw.grid, &raw.stamp, &why)) {
              Drop(topic, why);
            } else {
              raw.topic = topic;
              // Converting and hashing wait for the robot's turn, as for mapalign/robot_maps.
              raw_maps_.erase(robot.robot);
              raw_grids_[robot.robot] = std::move(raw);
              if (robots_.count(robot.robot) == 0 || gone_.count(robot.robot) || !alive) {
                Decode(robot.robot, now);
              }
            }
            WriterSeen(robot.robot, alive, "its map writer on " + topic, now);
          });
    }
  }

  // A robot known already keeps its newest sample undecoded (a copy of its deflated pixels)
  // until it is in line to be aligned: decoding and hashing 64 maps a second took more CPU than
  // the pipeline had, and under overload a robot is aligned once in many of its maps.
  void TakeRobotMaps(double now) {
    robot_maps_.TakeEach<mapalign_wire_RobotMapSample>([&](const auto& s, const auto& info) {
      if (s.robot == nullptr) return;
      TakeRobotMap(s, info, now);
      // The instance (the robot) with no writer left (`mapalign publish` exited): stale. A
      // writer that left before its map was taken leaves no sample of its own for that: the
      // map's state says it.
      WriterSeen(s.robot, info.instance_state == DDS_IST_ALIVE, "its map writer", now);
    });
  }

  void TakeRobotMap(const mapalign_wire_RobotMapSample& s, const dds_sample_info_t& info,
                    double now) {
    if (!info.valid_data) return;
    const auto held = robots_.find(s.robot);
    // A new robot, one back (its stale mark goes at once), or one whose writer has already
    // gone (its last map is passed on before the mark), is passed on now.
    if (held == robots_.end() || gone_.count(held->first) || info.instance_state != DDS_IST_ALIVE) {
      raw_maps_.erase(s.robot);
      raw_grids_.erase(s.robot);
      RobotMapIn in;
      std::string why;
      if (!FromWire(s, limits_, &in, &why)) return Drop(kRobotMapsTopic, why);
      return OnMap(in.robot, in.version, std::move(in.image), in.frame, in.stamp, now);
    }
    if (s.version == held->second.version) {  // back to the map it has: nothing newer waits
      raw_maps_.erase(held->first);
      return;
    }
    raw_grids_.erase(held->first);
    RawMap& raw = raw_maps_[held->first];
    raw.robot = s.robot;
    raw.frame_id = s.frame_id == nullptr ? "" : s.frame_id;
    raw.pixels.assign(s.pixels._buffer, s.pixels._buffer + s.pixels._length);
    raw.sample = s;
    raw.sample.robot = raw.robot.data();
    raw.sample.frame_id = s.frame_id == nullptr ? nullptr : raw.frame_id.data();
    raw.sample.pixels._buffer = raw.pixels.data();
    raw.sample.pixels._maximum = raw.sample.pixels._length;
    raw.sample.pixels._release = false;
  }

  // What a robot's map reader says of its writers, after the sample is passed on: none left
  // makes the robot stale (its last map passed on first: later, it would clear the mark), one
  // back clears the mark (a robot back with the map the fleet has gets no new map).
  void WriterSeen(const std::string& robot, bool alive, const std::string& what, double now) {
    if (robots_.count(robot) == 0) return;
    if (alive) {
      if (gone_.erase(robot)) tracker_.OnRobotBack(robot, now);
      return;
    }
    // Again when it was gone already: a map of a writer that came and went clears the mark.
    if (gone_.insert(robot).second) Log("robot " + robot + ": " + what + " is gone (stale)");
    Decode(robot, now);
    tracker_.OnRobotGone(robot, now);
  }

  // Passes the robot's kept sample, if any, to the tracker.
  void Decode(const std::string& robot, double now) {
    if (const auto g = raw_grids_.find(robot); g != raw_grids_.end()) {
      const RawGrid raw = std::move(g->second);
      raw_grids_.erase(g);
      try {
        std::optional<MapFrame> frame = raw.grid.frame;
        frame->frame_id = robot + "/map";
        MapImage image = GridToImage(raw.grid, raw.topic);
        const uint64_t version = ContentVersion(image);
        OnMap(robot, version, std::move(image), frame, raw.stamp, now);
      } catch (const Error& e) {
        Drop(raw.topic, e.what());
      }
    }
    const auto it = raw_maps_.find(robot);
    if (it == raw_maps_.end()) return;
    RobotMapIn in;
    std::string why;
    const bool ok = FromWire(it->second.sample, limits_, &in, &why);
    raw_maps_.erase(it);
    if (!ok) return Drop(kRobotMapsTopic, why);
    OnMap(in.robot, in.version, std::move(in.image), in.frame, in.stamp, now);
  }

  void DecodeRobotsInLine(double now) {
    if (raw_maps_.empty() && raw_grids_.empty()) return;
    std::set<std::string> waiting;
    for (const auto& [robot, raw] : raw_maps_) waiting.insert(robot);
    for (const auto& [robot, raw] : raw_grids_) waiting.insert(robot);
    for (const std::string& robot : tracker_.RobotsInLine(now, waiting)) Decode(robot, now);
  }

  void OnMap(const std::string& robot, uint64_t version, MapImage image,
             std::optional<MapFrame> frame, RosTime stamp, double now) {
    if (robot.empty() || robot[0] == '@') return Drop(kRobotMapsTopic, "reserved robot id");
    HeldMap& held = robots_[robot];
    if (version == held.version) return;  // the same map again
    const double changed =
        held.aligned.pixels.empty() ? 1.0 : fleet::ChangedFraction(held.aligned, image);
    held.image = std::move(image);
    held.frame = std::move(frame);
    held.stamp = stamp;
    held.version = version;
    fleet::RobotMap m;
    m.robot = robot;
    m.version = version;
    m.stamp_s = Seconds(stamp);
    m.width = held.image.width;
    m.height = held.image.height;
    if (held.frame) m.to_own_frame = PixelToMetric(*held.frame, held.image.height);
    tracker_.OnMap(m, changed, now);
  }

  const HeldMap* Held(const std::string& name) const {
    if (name == fleet::kReference) return reference_ ? &*reference_ : nullptr;
    const auto it = robots_.find(name);
    return it == robots_.end() ? nullptr : &it->second;
  }

  std::optional<MapFrame> FrameOfVersion(const std::string& name, uint64_t version) const {
    const HeldMap* held = Held(name);
    return held == nullptr ? std::nullopt : held->FrameOf(version);
  }

  // The detail of a map's current version (the one a job starts with), measured once per
  // version: the pair's reading scale is chosen here and travels in the job's options.
  MapDetail DetailOfCurrent(const std::string& name) {
    HeldMap* held =
        name == fleet::kReference ? (reference_ ? &*reference_ : nullptr) : &robots_.at(name);
    if (held == nullptr) return {};
    if (held->detail_version != held->version) {
      held->detail = DetailOf(held->image, options_.interpreter());
      held->detail_version = held->version;
    }
    return held->detail;
  }

  // Sends a map version once: the pipeline keeps it (TRANSIENT_LOCAL) and caches its
  // arrangement, so a reference or robot version it holds is never sent again.
  void EnsurePublished(const std::string& name, uint64_t version) {
    HeldMap* held =
        name == fleet::kReference ? (reference_ ? &*reference_ : nullptr) : &robots_.at(name);
    if (held == nullptr || held->published_version == version || held->version != version) return;
    MapOut out(MapIdOf(name), version, held->image);
    maps_.Write(out.sample());
    held->published_version = version;
  }

  // A lost job may be one whose map the pipeline no longer holds (the interpreter keeps a few
  // dozen maps): its versions go out again with the next job that needs them, else retrying
  // the same version waited for a map that was never sent again, timeout after timeout.
  void Unsent(const fleet::Job& job) {
    for (const auto& [name, version] :
         {std::pair{job.src, job.src_version}, {job.dst, job.dst_version}}) {
      HeldMap* held =
          name == fleet::kReference ? (reference_ ? &*reference_ : nullptr) : &robots_.at(name);
      if (held != nullptr && held->published_version == version) held->published_version = 0;
    }
  }

  void Start(const fleet::Job& job) {
    EnsurePublished(job.src, job.src_version);
    EnsurePublished(job.dst, job.dst_version);
    for (const auto& [name, version] :
         {std::pair{job.src, job.src_version}, {job.dst, job.dst_version}}) {
      if (name == fleet::kReference) continue;
      HeldMap& held = robots_.at(name);
      held.aligned = held.image;
      held.Remember(version);
    }
    Request r;
    r.job_id = job_prefix_ + job.job_id;
    r.src_map_id = MapIdOf(job.src);
    r.src_version = job.src_version;
    r.dst_map_id = MapIdOf(job.dst);
    r.dst_version = job.dst_version;
    r.config =
        JobConfig(PairOptions(OptionsForFrames(options_, FrameOfVersion(job.src, job.src_version),
                                               FrameOfVersion(job.dst, job.dst_version)),
                              DetailOfCurrent(job.src), DetailOfCurrent(job.dst)));
    r.timeout_ms = static_cast<uint32_t>(1000 * job_timeout_s_);
    r.client = "mapalign-fleet " + job_prefix_;  // unique per fleet process
    RequestOut out(r);
    requests_.Write(out.sample());
    jobs_[r.job_id] = job;
    job_start_ms_[r.job_id] = NowMs();
  }

  // A finished (or abandoned) job's request is unregistered: a long-running fleet would
  // otherwise keep every request it ever sent, in its writer and in every reader's instances.
  void Forget(std::string job_id) {
    Request key;
    key.job_id = job_id;
    RequestOut out(key);
    requests_.Unregister(out.sample());
    jobs_.erase(job_id);
    job_start_ms_.erase(job_id);
  }

  void TakeResults(double now) {
    results_.TakeEach<mapalign_wire_AlignmentResultSample>([&](const auto& s, const auto& info) {
      if (!info.valid_data || s.job_id == nullptr) return;
      const auto it = jobs_.find(s.job_id);
      if (it == jobs_.end()) return;  // another client's job, or one we gave up
      Result result;
      std::string why;
      if (!FromWire(s, limits_, &result, &why)) return Drop(kResultsTopic, why);
      fleet::JobResult r;
      r.job_id = it->second.job_id;
      r.aligned = result.status == "ok" && result.result.aligned;
      r.transform = result.result.transform;
      r.score = result.result.score;
      r.confidence = result.result.confidence;
      r.reason = result.status == "ok" || result.status == "no_alignment"
                     ? result.result.reason
                     : result.status + ": " + result.error;
      r.timed_out = result.status == "timeout";
      if (r.timed_out) Unsent(it->second);
      Forget(it->first);
      tracker_.OnResult(r, now);
    });
  }

  // The metric frame placements are given in, and its raster height.
  std::optional<MapFrame> FrameOf(const std::string& frame, int* height) const {
    const HeldMap* held = Held(frame);
    if (held == nullptr) return std::nullopt;
    *height = held->image.height;
    std::optional<MapFrame> f = held->frame;
    if (f && frame != fleet::kReference) f->frame_id = frame + "/map";
    return f;
  }

  void PublishPlacements(double now) {
    const std::vector<fleet::Placement> changed = tracker_.TakeChangedPlacements();
    for (const fleet::Placement& p : changed) {
      PlacementRecord record;
      record.robot = p.robot;
      record.version = p.version;
      record.stamp = StampOf(p.stamp_s);
      record.status = p.status;
      record.stale = p.stale;
      record.frame = p.frame;
      record.matrix = p.to_frame;
      record.score = p.score;
      record.confidence = p.confidence;
      record.reason = p.reason;
      int frame_height = 0;
      const std::optional<MapFrame> frame = FrameOf(p.frame, &frame_height);
      record.frame_id = frame ? frame->frame_id : p.frame;
      if (HeldMap* robot = p.robot == fleet::kReference ? nullptr : &robots_.at(p.robot);
          robot && p.status == "ok") {
        robot->placed_version = p.version;
        const std::optional<MapFrame>& placed_frame = robot->FrameOf(p.version);
        if (frame && placed_frame) {
          record.metric = ToMetric(p.to_frame, *placed_frame, robot->ImageOf(p.version).height,
                                   *frame, frame_height)
                              .matrix;
        }
      }
      latest_[p.robot] = record;
      PlacementOut out(record);
      placements_.Write(out.sample());
      status_.CountResults();
      Log("robot " + p.robot + ": " + p.status + (p.stale ? " (stale)" : "") + ", score " +
          std::to_string(p.score) + (p.reason.empty() ? "" : ", " + p.reason));
    }
    if (!changed.empty()) {
      PublishTfStatic();
      merge_due_ = true;
    }
    if (merge_due_ && now - last_merge_s_ >= merge_period_s_ && now >= next_merge_s_) {
      const double start_ms = NowMs();
      PublishMergedMap();
      next_merge_s_ = now + (NowMs() - start_ms) / 1000 / kMergeShare;
      last_merge_s_ = now;
      merge_due_ = false;
    }
  }

  // One TFMessage holding every placed robot: tf_static keeps the last message per publisher.
  void PublishTfStatic() {
    std::vector<geometry_msgs_msg_dds__TransformStamped_> transforms;
    std::vector<std::string> names;  // storage for the strings the samples point to
    names.reserve(2 * latest_.size());
    const double now = NowMs() / 1000;
    for (const auto& [robot, p] : latest_) {
      if (p.status != "ok" || !p.metric) continue;
      const auto& m = p.metric->m;
      const double yaw = std::atan2(m[3] - m[1], m[0] + m[4]);
      geometry_msgs_msg_dds__TransformStamped_ t{};
      t.header.stamp.sec = static_cast<int32_t>(now);
      names.push_back(p.frame_id);
      t.header.frame_id = const_cast<char*>(names.back().c_str());
      names.push_back(robot + "/map");
      t.child_frame_id = const_cast<char*>(names.back().c_str());
      t.transform.translation = {m[2], m[5], 0};
      t.transform.rotation = {0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
      transforms.push_back(t);
    }
    tf2_msgs_msg_dds__TFMessage_ msg{};
    msg.transforms._buffer = transforms.data();
    msg.transforms._length = msg.transforms._maximum = static_cast<uint32_t>(transforms.size());
    msg.transforms._release = false;
    tf_.Write(&msg);
  }

  void PublishMergedMap() {
    std::string frame_name;
    std::vector<fleet::PlacedMap> placed;
    for (const fleet::Placement& p : tracker_.Placements()) {
      const HeldMap* robot = Held(p.robot);
      if (p.status != "ok" || robot == nullptr) continue;
      frame_name = p.frame;
      placed.push_back({&robot->ImageOf(p.version), p.to_frame});
    }
    if (placed.empty()) return;
    const HeldMap* frame_map = Held(frame_name);
    if (frame_map == nullptr) return;
    if (frame_name == fleet::kReference) placed.push_back({&frame_map->image, Transform{}});
    try {
      Point shift;
      // In a floor plan's frame the building is the plan; a common frame of robots may grow.
      const MapImage merged =
          fleet::MergePlaced(placed, frame_map->image.width, frame_map->image.height, &shift,
                             frame_name == fleet::kReference ? 0.0 : 1.0);
      MapFrame frame;
      int frame_height = frame_map->image.height;
      if (const std::optional<MapFrame> f = FrameOf(frame_name, &frame_height)) {
        frame = *f;
      } else {
        frame.resolution = kDefaultResolution;
        frame.frame_id = frame_name == fleet::kReference ? "map" : frame_name + "/map";
      }
      const OccupancyGrid grid =
          ImageToGrid(merged, fleet::MergedFrame(frame, frame_height, shift, merged.height));
      const double now = NowMs() / 1000;
      OccupancyGridOut out(grid, {static_cast<int32_t>(now), 0});
      merged_.Write(out.sample());
    } catch (const Error& e) {
      Log(std::string("merged map not published: ") + e.what());
    }
  }

  proto::AlignOptions options_;
  std::string pattern_;
  Limits limits_;
  Participant participant_;
  Topic maps_topic_, requests_topic_, results_topic_, robot_maps_topic_, placements_topic_,
      tf_topic_, merged_topic_;
  Writer maps_, requests_, placements_, tf_, merged_;
  Reader results_, robot_maps_;
  dds_entity_t publications_;
  WaitSet waitset_{participant_};
  std::string job_prefix_;
  double merge_period_s_ = 2, last_merge_s_ = -1e300, next_merge_s_ = -1e300;
  bool merge_due_ = false;
  double job_timeout_s_ = 30;
  std::string reference_path_;
  std::optional<HeldMap> reference_;
  std::map<std::string, HeldMap> robots_;
  std::map<std::string, RosRobot> ros_robots_;
  // A robot's newest mapalign/robot_maps sample not decoded yet; `sample`'s strings and pixels
  // point into the other members.
  struct RawMap {
    mapalign_wire_RobotMapSample sample{};
    std::string robot, frame_id;
    std::vector<unsigned char> pixels;
  };
  std::map<std::string, RawMap> raw_maps_;
  // A ROS robot's newest grid not converted to an image yet.
  struct RawGrid {
    OccupancyGrid grid;
    RosTime stamp;
    std::string topic;
  };
  std::map<std::string, RawGrid> raw_grids_;
  std::set<std::string> gone_;                     // robots whose writer (either topic) left
  std::map<std::string, fleet::Job> jobs_;         // by pipeline job id
  std::map<std::string, PlacementRecord> latest_;  // what was last published per robot
  fleet::FleetTracker tracker_;
  std::map<std::string, double> job_start_ms_;  // pipeline job id -> when it was requested
  StatusPublisher status_;                      // last: its thread stops before the rest goes
};

int Run(const Args& args) {
  FleetNode node(args);
  node.Run();
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode(
      "mapalign-fleet", argc, argv, mapalign::wire::Run,
      {"config", "domain", "reference", "pattern", "merged-topic", "min-interval", "min-change",
       "job-timeout", "max-in-flight", "lost-factor", "confirm-below", "confirm-after",
       "merge-period", "pairwise"});
}
