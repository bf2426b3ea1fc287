// FleetTracker: which alignment to ask for when, and where every robot sits, from the answers.
// Everything is a function of the calls made (the clock is an argument), so the same calls give
// the same jobs and placements bit for bit.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "mapalign/fleet.h"

namespace mapalign::fleet {
namespace {

std::string Hex(uint64_t v) {
  char buffer[24];
  std::snprintf(buffer, sizeof(buffer), "%" PRIx64, v);
  return buffer;
}

bool Finite(const Transform& t) {
  for (double v : t.m) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// RMS distance between where two transforms put the 4 corners of a width x height raster.
double CornerRms(const Transform& a, const Transform& b, int width, int height) {
  const Point corners[4] = {
      {0, 0}, {double(width), 0}, {0, double(height)}, {double(width), double(height)}};
  double sum = 0;
  for (const Point& c : corners) {
    const Point p = a.Apply(c), q = b.Apply(c);
    sum += (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y);
  }
  return std::sqrt(sum / 4);
}

// A map version's own frame -> its pixels (identity when to_own_frame cannot be inverted,
// which a similarity from PixelToMetric always can).
Transform FromOwnFrame(const RobotMap& map) {
  Transform t;
  return Invert(map.to_own_frame, &t) ? t : Transform{};
}

// Whether answers for two versions a and b of one robot's map place it alike: the corners of
// b's raster, taken through the robot's own frame into a's pixels, land within `tolerance` px
// RMS of where b's answer puts them. (A template: FleetTracker::Robot::Answer is private.)
template <typename Answer>
bool SamePlace(const Answer& a, const Answer& b, double tolerance) {
  const Transform a_from_own = FromOwnFrame(a.map);
  const Transform via_a = Compose(a.placement.to_frame, Compose(a_from_own, b.map.to_own_frame));
  return CornerRms(via_a, b.placement.to_frame, b.map.width, b.map.height) <= tolerance;
}

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", v);
  return buffer;
}

// Union-find over graph node indices.
struct Components {
  explicit Components(size_t n) : parent(n) {
    for (size_t i = 0; i < n; ++i) parent[i] = i;
  }
  size_t Find(size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  bool Join(size_t a, size_t b) {
    a = Find(a), b = Find(b);
    if (a == b) return false;
    parent[std::max(a, b)] = std::min(a, b);
    return true;
  }
  std::vector<size_t> parent;
};

// An alignment waiting for a place: (started ever, last start, its key). Never started first,
// then longest waiting, then by name.
using InLine = std::tuple<bool, double, const std::pair<std::string, std::string>*>;
bool BeforeInLine(const InLine& a, const InLine& b) {
  if (std::get<0>(a) != std::get<0>(b)) return !std::get<0>(a);
  if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
  return *std::get<2>(a) < *std::get<2>(b);
}

}  // namespace

bool Placement::operator==(const Placement& o) const {
  return robot == o.robot && version == o.version && stamp_s == o.stamp_s && status == o.status &&
         stale == o.stale && frame == o.frame && to_frame.m == o.to_frame.m && score == o.score &&
         confidence == o.confidence && reason == o.reason;
}

double ChangedFraction(const MapImage& a, const MapImage& b) {
  if (a.width != b.width || a.height != b.height || a.pixels.empty() || b.pixels.empty() ||
      a.pixels.size() != b.pixels.size()) {
    return 1;
  }
  size_t differ = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) differ += a.pixels[i] != b.pixels[i];
  return double(differ) / double(a.pixels.size());
}

FleetTracker::FleetTracker(const FleetOptions& options, std::optional<RobotMap> reference)
    : options_(options), reference_(std::move(reference)) {
  if (!reference_ && !options_.pairwise) {
    throw Error(Error::Kind::kUsage,
                "a fleet without a reference map must align robots pairwise (pairwise: true)");
  }
  if (reference_) reference_->robot = kReference;
}

FleetTracker::Unit FleetTracker::NewUnit(const std::string& src, const std::string& dst) {
  Unit unit;
  unit.src = src;
  unit.dst = dst;
  return unit;
}

const RobotMap& FleetTracker::MapOf(const std::string& id) const {
  return id == kReference ? *reference_ : robots_.at(id).map;
}

void FleetTracker::OnMap(const RobotMap& map, double changed_fraction, double /*now_s*/) {
  if (map.robot.empty() || map.robot[0] == '@') {
    throw Error(Error::Kind::kInput,
                "fleet: robot id '" + map.robot + "' is empty or starts with '@'");
  }
  auto [it, is_new] = robots_.try_emplace(map.robot);
  Robot& robot = it->second;
  robot.map = map;
  robot.stale = false;
  if (is_new) {
    if (reference_) units_[{map.robot, kReference}] = NewUnit(map.robot, kReference);
    if (options_.pairwise) {
      for (const auto& [other, unused] : robots_) {
        if (other == map.robot) continue;
        const auto& [a, b] = std::minmax(other, map.robot);
        units_[{a, b}] = NewUnit(a, b);
      }
    }
  }
  // The caller measures the change against the version last aligned; the largest seen since the
  // last start is what a job started now would catch up on.
  for (auto& [key, unit] : units_) {
    if (key.first == map.robot || key.second == map.robot) {
      unit.change = std::max(unit.change, changed_fraction);
    }
  }
  if (robot.placement.status == "pending") {
    // Not answered yet: the placement names the version waiting.
    robot.placement.robot = map.robot;
    robot.placement.version = map.version;
    robot.placement.stamp_s = map.stamp_s;
  }
}

void FleetTracker::OnRobotGone(const std::string& robot, double /*now_s*/) {
  // Stale at once: the node decides when a writer counts as gone (e.g. after stale_after_s
  // without liveliness) and calls this then; OnMap clears it.
  const auto it = robots_.find(robot);
  if (it != robots_.end()) it->second.stale = true;
}

void FleetTracker::OnRobotBack(const std::string& robot, double /*now_s*/) {
  const auto it = robots_.find(robot);
  if (it != robots_.end()) it->second.stale = false;
}

bool FleetTracker::Eligible(const Unit& unit, double now_s) const {
  if (unit.in_flight) return false;
  const RobotMap& src = MapOf(unit.src);
  const RobotMap& dst = MapOf(unit.dst);
  if (!unit.answered) {
    // The first versions always qualify (and right away, unless a job of them expired).
    return !unit.started || now_s - unit.last_start_s >= options_.min_interval_s;
  }
  if (src.version == unit.done_src.version && dst.version == unit.done_dst.version) return false;
  if (now_s - unit.last_start_s < options_.min_interval_s) return false;
  return unit.change >= options_.min_change;
}

std::vector<std::string> FleetTracker::RobotsInLine(double now_s,
                                                    const std::set<std::string>& waiting) const {
  const size_t active = jobs_.size() - jobs_presumed_lost();
  if (active >= options_.max_in_flight) return {};
  std::vector<InLine> line;
  for (const auto& [key, unit] : units_) {
    const bool newer = waiting.count(unit.src) || waiting.count(unit.dst);
    if (Eligible(unit, now_s) ||
        (newer && !unit.in_flight &&
         (!unit.started || now_s - unit.last_start_s >= options_.min_interval_s))) {
      line.emplace_back(unit.started, unit.last_start_s, &key);
    }
  }
  std::sort(line.begin(), line.end(), BeforeInLine);
  std::vector<std::string> robots;
  for (size_t i = 0; i < line.size() && i < options_.max_in_flight - active; ++i) {
    for (const std::string& r : {std::get<2>(line[i])->first, std::get<2>(line[i])->second}) {
      if (r != kReference && std::find(robots.begin(), robots.end(), r) == robots.end()) {
        robots.push_back(r);
      }
    }
  }
  return robots;
}

std::vector<Job> FleetTracker::JobsToStart(double now_s) {
  std::vector<Job> started;
  size_t active = jobs_.size() - jobs_presumed_lost();
  if (active >= options_.max_in_flight) return started;
  // Longest waiting first (never started before all), then by name: under overload every unit
  // comes round within ceil(units / max_in_flight) rounds.
  std::vector<InLine> eligible;
  for (const auto& [key, unit] : units_) {
    if (Eligible(unit, now_s)) eligible.emplace_back(unit.started, unit.last_start_s, &key);
  }
  std::sort(eligible.begin(), eligible.end(), BeforeInLine);
  for (const auto& candidate : eligible) {
    if (active >= options_.max_in_flight) break;
    Unit& unit = units_.at(*std::get<2>(candidate));
    const uint64_t seq = next_seq_++;
    InFlight f;
    f.unit = *std::get<2>(candidate);
    f.src = MapOf(unit.src);
    f.dst = MapOf(unit.dst);
    f.job.src = unit.src;
    f.job.src_version = f.src.version;
    f.job.dst = unit.dst;
    f.job.dst_version = f.dst.version;
    f.job.job_id = "fleet/" + std::to_string(seq) + ":" + unit.src + "@" + Hex(f.src.version) +
                   "->" + unit.dst + "@" + Hex(f.dst.version);
    f.started_s = now_s;
    f.change = unit.change;
    unit.started = true;
    unit.last_start_s = now_s;
    unit.change = 0;
    unit.in_flight = true;
    started.push_back(f.job);
    job_seq_[f.job.job_id] = seq;
    jobs_.emplace(seq, std::move(f));
    ++active;
  }
  return started;
}

void FleetTracker::OnResult(const JobResult& result, double now_s) {
  const auto id = job_seq_.find(result.job_id);
  if (id == job_seq_.end()) return;  // expired, or answered already
  const uint64_t seq = id->second;
  const auto job = jobs_.find(seq);
  const InFlight f = std::move(job->second);
  jobs_.erase(job);
  job_seq_.erase(id);
  if (result.timed_out) {
    if (!f.lost) {
      Unit& unit = units_.at(f.unit);
      unit.in_flight = false;
      unit.change = std::max(unit.change, f.change);
    }
    return;
  }
  // A late answer of a presumed-lost job counts too: it says how long jobs take now.
  recent_durations_.push_back(now_s - f.started_s);
  while (recent_durations_.size() > kRecentPerPlace * options_.max_in_flight) {
    recent_durations_.pop_front();
  }
  // A job is never cancelled by a newer version of its maps: it finishes and answers the
  // versions it was started with. A robot publishing faster than the pipeline aligns must still
  // get placed; its newest version waits for the next job.
  Unit& unit = units_.at(f.unit);
  if (!f.lost) unit.in_flight = false;
  // A presumed-lost job answering after a later job of its alignment would put an older
  // answer back.
  if (seq < unit.answered_seq) return;
  unit.answered_seq = seq;
  unit.answered = true;
  unit.done_src = f.src;
  unit.done_dst = f.dst;
  unit.ok = result.aligned && Finite(result.transform);
  Transform inverse;
  if (unit.ok && !Invert(result.transform, &inverse)) unit.ok = false;
  unit.transform = unit.ok ? result.transform : Transform{};
  unit.score = unit.ok ? result.score : 0;
  unit.confidence = unit.ok ? result.confidence : 0;
  unit.reason = unit.ok           ? std::string()
                : !result.aligned ? result.reason
                                  : "alignment is not an invertible finite transform";
  if (options_.pairwise) return;  // placements come from the graph of edges

  Robot& robot = robots_.at(f.src.robot);
  Placement p;
  p.robot = f.src.robot;
  p.version = f.src.version;
  p.stamp_s = f.src.stamp_s;
  if (unit.ok) {
    p.status = "ok";
    p.frame = kReference;
    p.to_frame = unit.transform;
    p.score = unit.score;
    p.confidence = unit.confidence;
    const Robot::Answer answer{p, f.src};
    if (Confirmed(robot, answer)) {
      robot.last_ok = answer;
      robot.unconfirmed.reset();
    } else {
      robot.unconfirmed = answer;
      robot.unconfirmed_since_s = now_s;
      const std::string why = "version " + Hex(f.src.version) + " aligned at confidence " +
                              Number(p.confidence) + " (below " + Number(options_.confirm_below) +
                              "): waiting for a later version to agree";
      if (robot.last_ok) {
        p = robot.last_ok->placement;
      } else {
        p = Placement{};
        p.robot = f.src.robot;
        p.version = robot.map.version;
        p.stamp_s = robot.map.stamp_s;
      }
      p.reason = why;
    }
  } else if (robot.last_ok) {
    // Placed by an older map is better than unplaced: keep the last ok placement, and say why
    // the newer version did not align.
    p = robot.last_ok->placement;
    p.reason = unit.reason;
  } else {
    p.status = "no_alignment";
    p.reason = unit.reason;
  }
  robot.placement = p;
}

// An answer is published at once when it is confident enough, or when it agrees with the
// placement published (a robot placed and still placed there) or with the unconfirmed answer
// for another version (two versions seeing different walls place the robot alike).
bool FleetTracker::Confirmed(const Robot& robot, const Robot::Answer& answer) const {
  if (!(answer.placement.confidence < options_.confirm_below)) return true;
  const double tolerance = options_.cycle_tolerance_px;
  if (robot.last_ok && SamePlace(*robot.last_ok, answer, tolerance)) return true;
  return robot.unconfirmed && robot.unconfirmed->map.version != answer.map.version &&
         SamePlace(*robot.unconfirmed, answer, tolerance);
}

void FleetTracker::ReleaseUnconfirmed(double now_s) {
  if (!reference_ || options_.pairwise) return;
  for (auto& [id, robot] : robots_) {
    if (!robot.unconfirmed || now_s - robot.unconfirmed_since_s < options_.confirm_after_s) {
      continue;
    }
    const Unit& unit = units_.at({id, kReference});
    const bool newer =
        robot.map.version != unit.done_src.version && unit.change >= options_.min_change;
    if (unit.in_flight || newer) continue;  // the newer version's answer decides
    robot.last_ok = std::move(robot.unconfirmed);
    robot.unconfirmed.reset();
    Placement& p = robot.last_ok->placement;
    p.reason = "unconfirmed: no later version within " + Number(options_.confirm_after_s) + " s";
    robot.placement = p;
  }
}

std::vector<Job> FleetTracker::ExpireJobs(double now_s) {
  std::vector<Job> expired;
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const InFlight& f = it->second;
    if (now_s - f.started_s < options_.job_timeout_s) {
      ++it;
      continue;
    }
    if (!f.lost) {  // a presumed-lost one gave its unit back already
      Unit& unit = units_.at(f.unit);
      unit.in_flight = false;
      // The change it was to catch up on is still to be caught up on.
      unit.change = std::max(unit.change, f.change);
    }
    expired.push_back(f.job);
    job_seq_.erase(f.job.job_id);
    it = jobs_.erase(it);
  }
  return expired;
}

std::vector<Job> FleetTracker::PresumeLost(double now_s) {
  std::vector<Job> lost;
  // Without an answer yet there is nothing to compare with: only the timeout applies.
  if (!(options_.lost_factor > 0) || recent_durations_.empty()) return lost;
  const double longest = *std::max_element(recent_durations_.begin(), recent_durations_.end());
  // Sooner than min_interval_s would re-align the robot sooner than it may be anyway.
  const double after = std::max(options_.min_interval_s, options_.lost_factor * longest);
  size_t presumed = jobs_presumed_lost();
  for (auto& [seq, f] : jobs_) {  // oldest first
    if (presumed >= kLostPerPlace * options_.max_in_flight) break;
    if (f.lost || now_s - f.started_s < after) continue;
    f.lost = true;
    ++presumed;
    Unit& unit = units_.at(f.unit);
    unit.in_flight = false;
    unit.change = std::max(unit.change, f.change);
    lost.push_back(f.job);
  }
  return lost;
}

size_t FleetTracker::jobs_in_flight() const { return jobs_.size(); }

size_t FleetTracker::jobs_presumed_lost() const {
  size_t n = 0;
  for (const auto& [seq, f] : jobs_) n += f.lost;
  return n;
}

std::vector<Placement> FleetTracker::Placements() const {
  std::vector<Placement> out;
  if (options_.pairwise) {
    out = GraphPlacements();
  } else {
    for (const auto& [id, robot] : robots_) out.push_back(robot.placement);
  }
  for (Placement& p : out) p.stale = robots_.at(p.robot).stale;
  return out;
}

std::vector<Placement> FleetTracker::TakeChangedPlacements() {
  std::vector<Placement> changed;
  for (Placement& p : Placements()) {
    const auto it = taken_.find(p.robot);
    if (it != taken_.end() && it->second == p) continue;
    taken_[p.robot] = p;
    changed.push_back(std::move(p));
  }
  return changed;
}

// Pairwise: the robots (and the reference) are nodes, the latest successful answers are edges.
// A maximum spanning forest by confidence (then score) places every robot of a component relative
// to one node; an edge off the forest that contradicts the forest's path between its ends reveals a
// wrong alignment on that cycle, and the least confident edge of the cycle goes.
std::vector<Placement> FleetTracker::GraphPlacements() const {
  std::vector<std::string> names;  // node index -> name; the reference first when there is one
  if (reference_) names.push_back(kReference);
  for (const auto& [id, robot] : robots_) names.push_back(id);
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < names.size(); ++i) index[names[i]] = i;

  // An edge's answer aligned two particular versions; it relates the two robots' own frames
  // (RobotMap::to_own_frame), where answers for different versions of one robot compose: a
  // SLAM grid that grew between them may have moved its origin, and its pixels with it.
  struct Edge {
    const Unit* unit;
    size_t a, b;           // src, dst node
    Transform own_to_own;  // src's own frame -> dst's own frame
  };
  std::vector<Edge> edges;
  for (const auto& [key, unit] : units_) {
    if (!unit.answered || !unit.ok) continue;
    const Transform own_to_own =
        Compose(unit.done_dst.to_own_frame, Compose(unit.transform, FromOwnFrame(unit.done_src)));
    edges.push_back({&unit, index.at(unit.src), index.at(unit.dst), own_to_own});
  }
  // Kruskal's order: most confident first, then best score, ties by names (the key order
  // units_ has).
  std::stable_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return std::make_pair(x.unit->confidence, x.unit->score) >
           std::make_pair(y.unit->confidence, y.unit->score);
  });
  std::vector<bool> rejected(edges.size(), false);

  const size_t n = names.size();
  std::vector<std::vector<size_t>> tree(n);  // node -> incident tree edges
  std::vector<size_t> parent_edge(n), depth(n), root(n);
  std::vector<Transform> to_root(n);
  std::vector<double> path_score(n), path_confidence(n);
  std::vector<bool> in_tree(edges.size());
  auto build = [&] {
    for (auto& t : tree) t.clear();
    std::fill(in_tree.begin(), in_tree.end(), false);
    Components components(n);
    for (size_t e = 0; e < edges.size(); ++e) {
      if (rejected[e] || !components.Join(edges[e].a, edges[e].b)) continue;
      in_tree[e] = true;
      tree[edges[e].a].push_back(e);
      tree[edges[e].b].push_back(e);
    }
    // Root every tree at its smallest node (the reference when it is there: it is node 0), and
    // walk it breadth first composing transforms towards the root.
    std::vector<bool> seen(n, false);
    for (size_t r = 0; r < n; ++r) {
      if (seen[r]) continue;
      seen[r] = true;
      root[r] = r, depth[r] = 0, to_root[r] = Transform{}, path_score[r] = 1,
      path_confidence[r] = 1;
      parent_edge[r] = edges.size();
      std::vector<size_t> queue{r};
      for (size_t q = 0; q < queue.size(); ++q) {
        const size_t p = queue[q];
        // Children in name order, for the same walk whatever the insertion order.
        std::vector<std::pair<size_t, size_t>> next;  // (child, edge)
        for (size_t e : tree[p]) {
          const size_t c = edges[e].a == p ? edges[e].b : edges[e].a;
          if (!seen[c]) next.emplace_back(c, e);
        }
        std::sort(next.begin(), next.end());
        for (const auto& [c, e] : next) {
          seen[c] = true;
          root[c] = r, depth[c] = depth[p] + 1, parent_edge[c] = e;
          const Unit& u = *edges[e].unit;
          Transform step = edges[e].own_to_own;  // c -> p when c is the edge's source
          if (edges[e].a != c) Invert(edges[e].own_to_own, &step);
          to_root[c] = Compose(to_root[p], step);
          path_score[c] = std::min(path_score[p], u.score);
          path_confidence[c] = path_confidence[p] * u.confidence;
          queue.push_back(c);
        }
      }
    }
  };
  // Every round rejects one edge, so this ends within edges.size() rounds. Of the edges on
  // cycles that disagree, the one on the most such cycles goes (ties: the least confident, the
  // last in Kruskal's order). With one disagreeing cycle that is its least confident edge
  // (always the edge off the tree: the tree took the better ones); with several, a wrong edge
  // that the tree took shows up on all of them and goes, where "least confident of the
  // cycle" alone would keep it and reject the right edges around it one by one.
  std::vector<size_t> votes(edges.size());
  for (size_t round = 0; round <= edges.size(); ++round) {
    build();
    std::fill(votes.begin(), votes.end(), 0);
    bool consistent = true;
    for (size_t e = 0; e < edges.size(); ++e) {
      if (rejected[e] || in_tree[e]) continue;
      const Edge& edge = edges[e];
      Transform from_b;
      Invert(to_root[edge.b], &from_b);
      // The tree's path between the edge's ends, in the pixels of the versions it aligned.
      const RobotMap& src = edge.unit->done_src;
      const Transform path = Compose(FromOwnFrame(edge.unit->done_dst),
                                     Compose(from_b, Compose(to_root[edge.a], src.to_own_frame)));
      if (CornerRms(path, edge.unit->transform, src.width, src.height) <=
          options_.cycle_tolerance_px) {
        continue;
      }
      // The cycle: this edge and the tree path between its ends.
      consistent = false;
      ++votes[e];
      size_t x = edge.a, y = edge.b;
      while (x != y) {
        size_t& deeper = depth[x] >= depth[y] ? x : y;
        const size_t pe = parent_edge[deeper];
        ++votes[pe];
        deeper = edges[pe].a == deeper ? edges[pe].b : edges[pe].a;
      }
    }
    if (consistent) break;
    size_t worst = 0;
    for (size_t e = 1; e < edges.size(); ++e) {
      if (votes[e] >= votes[worst]) worst = e;
    }
    rejected[worst] = true;
  }

  // The frame: the reference's component, else the largest (ties: the smallest root name; the
  // root of a component is its smallest node).
  std::vector<size_t> size(n, 0);
  for (size_t i = 0; i < n; ++i) ++size[root[i]];
  size_t frame = 0;
  if (!reference_) {
    for (size_t i = 0; i < n; ++i) {
      if (root[i] == i &&
          (size[i] > size[frame] || (size[i] == size[frame] && names[i] < names[frame]))) {
        frame = i;
      }
    }
  }

  // Placements are into the pixels of the frame's newest version (the reference's only one).
  const Transform into_frame = n == 0 ? Transform{} : FromOwnFrame(MapOf(names[frame]));
  std::vector<Placement> out;
  for (const auto& [id, robot] : robots_) {
    const size_t i = index.at(id);
    Placement p;
    p.robot = id;
    p.version = robot.map.version;
    p.stamp_s = robot.map.stamp_s;
    if (n > 0 && root[i] == frame) {
      p.status = "ok";
      p.frame = names[frame];
      p.score = path_score[i];
      p.confidence = path_confidence[i];
      const RobotMap* placed = &robot.map;
      if (i != frame) {
        // The version the edge that attaches it aligned.
        const Unit& u = *edges[parent_edge[i]].unit;
        placed = u.src == id ? &u.done_src : &u.done_dst;
        p.version = placed->version;
        p.stamp_s = placed->stamp_s;
      }
      p.to_frame = Compose(into_frame, Compose(to_root[i], placed->to_own_frame));
      out.push_back(p);
      continue;
    }
    // Not connected to the frame: "pending" while none of its alignments has answered yet.
    bool any_answer = false;
    std::string failure;
    for (const auto& [key, unit] : units_) {
      if (key.first != id && key.second != id) continue;
      any_answer = any_answer || unit.answered;
      if (unit.answered && !unit.ok && failure.empty()) failure = unit.reason;
    }
    if (!any_answer) {
      p.status = "pending";
    } else {
      p.status = "unconnected";
      p.reason = "no accepted alignment path to " + names[frame];
      if (reference_) {
        const Unit& own = units_.at({id, kReference});
        if (own.answered && !own.ok) failure = own.reason;
      }
      if (!failure.empty()) p.reason += " (" + failure + ")";
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace mapalign::fleet
