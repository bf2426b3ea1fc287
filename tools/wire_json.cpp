#include "wire_json.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "mapalign/wire/dds_node.h"
#include "result_json.h"

namespace mapalign::cli {
namespace {

const wire::Limits kLimits;

std::string S(const char* s) { return s ? std::string(s) : std::string(); }
std::string J(const char* s) { return JsonString(S(s)); }
std::string J(const std::string& s) { return JsonString(s); }
std::string N(double v) { return JsonNumber(v); }
std::string U(uint64_t v) { return std::to_string(v); }
std::string I(int64_t v) { return std::to_string(v); }
std::string B(bool v) { return v ? "true" : "false"; }

template <class T, class F>
std::string Array(const T* items, size_t n, F item) {
  std::string out = "[";
  for (size_t i = 0; i < n; ++i) out += (i ? "," : "") + item(items[i]);
  return out + "]";
}

std::string Invalid(const std::string& why) { return ",\"invalid\":" + J(why); }

// A text field: itself with `full`, else its size and hash.
std::string TextField(const std::string& text, bool full) {
  if (full) return J(text);
  return "{\"bytes\":" + U(text.size()) + ",\"hash\":\"" + HashHex(text.data(), text.size()) +
         "\"}";
}

// Pixels: count, the hash of the decoded gray levels and how many are light (>= 200, free
// space), dark (< 100, walls) and gray (the rest: unknown).
std::string PixelsJson(const std::vector<uint8_t>& pixels, uint32_t encoded_bytes, uint8_t encoding,
                       bool full) {
  std::string out = "{\"count\":" + U(pixels.size()) + ",\"encoding\":" +
                    J(encoding == 1   ? "zlib"
                      : encoding == 0 ? "raw"
                                      : "unknown") +
                    ",\"bytes_on_wire\":" + U(encoded_bytes);
  if (full) {
    out += ",\"values\":" + Array(pixels.data(), pixels.size(), [](uint8_t v) { return U(v); });
  } else {
    size_t free = 0, occupied = 0;
    for (uint8_t v : pixels) {
      free += v >= 200;
      occupied += v < 100;
    }
    out += ",\"hash\":\"" + HashHex(pixels.data(), pixels.size()) + "\",\"light\":" + U(free) +
           ",\"dark\":" + U(occupied) + ",\"gray\":" + U(pixels.size() - free - occupied);
  }
  return out + "}";
}

std::string SegmentsJson(const std::vector<Segment>& segments, bool full) {
  if (!full) return U(segments.size());
  std::string out = "[";
  for (size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    out += (i ? ",[" : "[") + N(s.a.x) + "," + N(s.a.y) + "," + N(s.b.x) + "," + N(s.b.y) + "]";
  }
  return out + "]";
}

std::string MapJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_MapSample*>(p);
  std::string out = "{\"map_id\":" + J(s.map_id) + ",\"version\":\"" + Hex64(s.version) +
                    "\",\"width\":" + I(s.width) + ",\"height\":" + I(s.height) +
                    ",\"resolution\":" + N(s.resolution) + ",\"origin\":[" + N(s.origin_x) + "," +
                    N(s.origin_y) + "]";
  MapImage map;
  std::string why;
  uint64_t content = 0;
  if (!wire::FromWire(s, kLimits, &map, &why, &content)) {
    out += ",\"bytes_on_wire\":" + U(s.pixels._length) + Invalid(why);
    return out + "}";
  }
  out += ",\"pixels\":" + PixelsJson(map.pixels, s.pixels._length, s.encoding, full);
  out += ",\"drawn_walls\":" + SegmentsJson(map.drawn_walls, full);
  return out + "}";
}

std::string ArrangementSampleJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_ArrangementSample*>(p);
  std::string out = "{\"map_id\":" + J(s.map_id) + ",\"version\":\"" + Hex64(s.version) +
                    "\",\"interpreter_config\":\"" + Hex64(s.interpreter_config) + "\"";
  wire::ArrangementIn in;
  std::string why;
  if (!wire::FromWire(s, kLimits, &in, &why)) return out + Invalid(why) + "}";
  out += ",\"error\":" + J(in.error);
  if (!in.error.empty()) return out + "}";
  const Arrangement& a = in.arrangement;
  out += ",\"interpret_ms\":" + N(in.interpret_ms);
  const std::string text = ArrangementJson(a, in.key.map_id);
  if (full) return out + ",\"arrangement\":" + text + "}";
  out += ",\"image\":{\"width\":" + I(a.image_width) + ",\"height\":" + I(a.image_height) + "}";
  out += ",\"orientations_deg\":" +
         Array(a.orientations_deg.data(), a.orientations_deg.size(), [](double v) { return N(v); });
  out += ",\"lines\":" + U(a.lines.size()) + ",\"walls\":" + U(a.walls.size()) +
         ",\"faces\":" + U(a.faces.size()) + ",\"wall_points\":" + U(a.wall_points.size()) +
         ",\"free_points\":" + U(a.free_points.size());
  out += ",\"hash\":\"" + HashHex(text.data(), text.size()) + "\"";
  return out + "}";
}

std::string MapRef(const std::string& id, uint64_t version) {
  return "{\"map_id\":" + J(id) + ",\"version\":\"" + Hex64(version) + "\"}";
}

std::string RequestJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_AlignmentRequest*>(p);
  wire::Request r;
  std::string why;
  if (!wire::FromWire(s, kLimits, &r, &why))
    return "{\"job_id\":" + J(s.job_id) + Invalid(why) + "}";
  std::string out = "{\"job_id\":" + J(r.job_id) +
                    ",\"src\":" + MapRef(r.src_map_id, r.src_version) +
                    ",\"dst\":" + MapRef(r.dst_map_id, r.dst_version) +
                    ",\"timeout_ms\":" + U(r.timeout_ms) + ",\"client\":" + J(r.client);
  const bool defaults = r.config.find_first_not_of(" \t\r\n") == std::string::npos ||
                        r.config == wire::OptionsToText(DefaultOptions());
  out += ",\"config\":" + TextField(r.config, full) + ",\"config_is_default\":" + B(defaults);
  proto::AlignOptions options;
  if (!wire::OptionsFromText(r.config, &options, &why)) out += ",\"config_invalid\":" + J(why);
  return out + "}";
}

std::string MatrixRow(const Transform& t) {
  return Array(t.m.data(), t.m.size(), [](double v) { return N(v); });
}

std::string BatchJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_HypothesisBatch*>(p);
  wire::Batch b;
  std::string why;
  if (!wire::FromWire(s, kLimits, &b, &why)) {
    return "{\"job_id\":" + J(s.job_id) + ",\"round\":" + U(s.round) +
           ",\"batch_index\":" + U(s.batch_index) + Invalid(why) + "}";
  }
  std::string out = "{\"slot\":" + U(b.slot) + ",\"job_id\":" + J(b.job_id) +
                    ",\"round\":" + U(b.round) + ",\"batch_index\":" + U(b.batch_index) +
                    ",\"batch_count\":" + U(b.batch_count) + ",\"scorer_id\":" + J(b.scorer_id) +
                    ",\"attempt\":" + U(b.attempt) +
                    ",\"src\":" + MapRef(b.src_map_id, b.src_version) +
                    ",\"dst\":" + MapRef(b.dst_map_id, b.dst_version) +
                    ",\"src_interpreter_config\":\"" + Hex64(b.src_interpreter_config) +
                    "\",\"dst_interpreter_config\":\"" + Hex64(b.dst_interpreter_config) + "\"";
  if (b.round == 0) {
    out += ",\"generated\":" + U(b.generated) + ",\"hypothesize_ms\":" + N(b.hypothesize_ms) +
           ",\"error\":" + J(b.error);
  }
  if (full) {
    out += ",\"hypotheses\":" +
           Array(b.hypotheses.data(), b.hypotheses.size(), [&](const Hypothesis& h) {
             std::string e = "{\"id\":" + U(h.id) + ",\"matrix\":" + MatrixRow(h.transform);
             if (b.round == 0)
               e += ",\"src_face\":" + I(h.src_face) + ",\"dst_face\":" + I(h.dst_face);
             return e + "}";
           });
  } else {
    out += ",\"hypotheses\":{\"count\":" + U(b.hypotheses.size());
    if (!b.hypotheses.empty()) {
      out += ",\"first_id\":" + U(b.hypotheses.front().id) +
             ",\"last_id\":" + U(b.hypotheses.back().id);
    }
    out +=
        ",\"hash\":\"" + HashHex(s.matrices._buffer, s.matrices._length * sizeof(double)) + "\"}";
  }
  if (b.round == wire::kRefineRound) {
    out += ",\"start_scores\":" +
           Array(b.start_scores.data(), b.start_scores.size(), [](double v) { return N(v); });
    out += ",\"options\":" + TextField(b.options, full);
  }
  return out + "}";
}

std::string ScoresJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_ScoreBatch*>(p);
  wire::Scores sc;
  std::string why;
  if (!wire::FromWire(s, kLimits, &sc, &why)) {
    return "{\"job_id\":" + J(s.job_id) + ",\"round\":" + U(s.round) +
           ",\"batch_index\":" + U(s.batch_index) + Invalid(why) + "}";
  }
  std::string out = "{\"job_id\":" + J(sc.job_id) + ",\"round\":" + U(sc.round) +
                    ",\"batch_index\":" + U(sc.batch_index) + ",\"scorer_id\":" + J(sc.scorer_id) +
                    ",\"attempt\":" + U(sc.attempt);
  if (!sc.refined.empty()) {
    out += ",\"refined\":" +
           Array(sc.refined.data(), sc.refined.size(), [](const RefinedCandidate& r) {
             return "{\"id\":" + U(r.hypothesis_id) + ",\"score\":" + N(r.score) +
                    ",\"quality\":" + N(r.quality) + ",\"conflict\":" + N(r.conflict) +
                    ",\"matrix\":" + MatrixRow(r.transform) + "}";
           });
  } else if (full) {
    out += ",\"scores\":" + Array(sc.scores.data(), sc.scores.size(), [](const MatchScore& m) {
             return "[" + U(m.hypothesis_id) + "," + N(m.score) + "]";
           });
  } else {
    double best = 0;
    for (const MatchScore& m : sc.scores) best = std::max(best, m.score);
    out += ",\"scores\":{\"count\":" + U(sc.scores.size()) + ",\"max\":" + N(best) +
           ",\"hash\":\"" + HashHex(s.scores._buffer, s.scores._length * sizeof(double)) + "\"}";
  }
  return out + "}";
}

const char* ErrorKindName(mapalign_wire_ErrorKind k) {
  switch (k) {
    case mapalign_wire_ERROR_KIND_NONE:
      return "none";
    case mapalign_wire_ERROR_KIND_USAGE:
      return "usage";
    case mapalign_wire_ERROR_KIND_CONFIG:
      return "config";
    case mapalign_wire_ERROR_KIND_INPUT:
      return "input";
    case mapalign_wire_ERROR_KIND_INTERNAL:
      return "internal";
  }
  return "unknown";
}

std::string ResultJson(const void* p, bool /*full*/) {
  const auto& s = *static_cast<const mapalign_wire_AlignmentResultSample*>(p);
  wire::Result r;
  std::string why;
  std::string out = "{\"job_id\":" + J(s.job_id) + ",\"status\":" + J(s.status);
  if (!wire::FromWire(s, kLimits, &r, &why)) return out + Invalid(why) + "}";
  out += ",\"error\":" + J(r.error) + ",\"error_kind\":" + J(ErrorKindName(s.error_kind)) +
         ",\"scorers_used\":" + U(r.scorers_used);
  if (r.status == "error" || r.status == "timeout") return out + ",\"result\":null}";
  // align's JSON, without the file names it cannot know here.
  std::string result = AlignmentJson(r.result, ResultMaps{});
  const std::string names = ",\"src\":\"\",\"dst\":\"\"";
  const size_t at = result.find(names);
  if (at != std::string::npos) result.erase(at, names.size());
  return out + ",\"result\":" + result + "}";
}

std::string ScorerJson(const void* p, bool) {
  const auto& s = *static_cast<const mapalign_wire_ScorerStatus*>(p);
  wire::ScorerInfo si;
  std::string why;
  if (!wire::FromWire(s, kLimits, &si, &why))
    return "{\"scorer_id\":" + J(s.scorer_id) + Invalid(why) + "}";
  return "{\"scorer_id\":" + J(si.scorer_id) + ",\"host\":" + J(si.host) + ",\"pid\":" + I(si.pid) +
         ",\"capacity\":" + U(si.capacity) + ",\"threads\":" + U(si.threads) + "}";
}

std::string FrameJson(const std::optional<MapFrame>& f) {
  if (!f) return "null";
  return "{\"frame_id\":" + J(f->frame_id) + ",\"resolution\":" + N(f->resolution) +
         ",\"origin\":{\"x\":" + N(f->origin_x) + ",\"y\":" + N(f->origin_y) +
         ",\"yaw\":" + N(f->origin_yaw) + "}}";
}

std::string RobotMapJson(const void* p, bool full) {
  const auto& s = *static_cast<const mapalign_wire_RobotMapSample*>(p);
  std::string out = "{\"robot\":" + J(s.robot) + ",\"version\":\"" + Hex64(s.version) +
                    "\",\"stamp\":" + N(s.stamp_sec + s.stamp_nanosec * 1e-9) +
                    ",\"width\":" + I(s.width) + ",\"height\":" + I(s.height);
  wire::RobotMapIn in;
  std::string why;
  if (!wire::FromWire(s, kLimits, &in, &why)) {
    return out + ",\"bytes_on_wire\":" + U(s.pixels._length) + Invalid(why) + "}";
  }
  out += ",\"frame\":" + FrameJson(in.frame);
  out += ",\"pixels\":" + PixelsJson(in.image.pixels, s.pixels._length, s.encoding, full);
  return out + "}";
}

std::string PlacementSampleJson(const void* p, bool) {
  const auto& s = *static_cast<const mapalign_wire_PlacementSample*>(p);
  wire::PlacementRecord r;
  std::string why;
  if (!wire::FromWire(s, kLimits, &r, &why)) return "{\"robot\":" + J(s.robot) + Invalid(why) + "}";
  return PlacementJson(r);
}

std::string StatusSampleJson(const void* p, bool) {
  const auto& s = *static_cast<const mapalign_wire_NodeStatus*>(p);
  wire::NodeStatusRecord r;
  std::string why;
  if (!wire::FromWire(s, kLimits, &r, &why))
    return "{\"node_id\":" + J(s.node_id) + Invalid(why) + "}";
  return NodeStatusJson(r);
}

std::string RosTimeJson(const builtin_interfaces_msg_dds__Time_& t) {
  return "{\"sec\":" + I(t.sec) + ",\"nanosec\":" + U(t.nanosec) + "}";
}

std::string GridJson(const void* p, bool full) {
  const auto& s = *static_cast<const nav_msgs_msg_dds__OccupancyGrid_*>(p);
  std::string out = "{\"header\":{\"stamp\":" + RosTimeJson(s.header.stamp) +
                    ",\"frame_id\":" + J(s.header.frame_id) + "}";
  const auto& o = s.info.origin;
  out += ",\"info\":{\"map_load_time\":" + RosTimeJson(s.info.map_load_time) +
         ",\"resolution\":" + N(s.info.resolution) + ",\"width\":" + U(s.info.width) +
         ",\"height\":" + U(s.info.height) + ",\"origin\":{\"position\":[" + N(o.position.x) + "," +
         N(o.position.y) + "," + N(o.position.z) + "],\"orientation\":[" + N(o.orientation.x) +
         "," + N(o.orientation.y) + "," + N(o.orientation.z) + "," + N(o.orientation.w) +
         "],\"yaw\":" + N(2 * std::atan2(o.orientation.z, o.orientation.w)) + "}}";
  OccupancyGrid grid;
  wire::RosTime stamp;
  std::string why;
  if (!wire::FromWire(s, kLimits, &grid, &stamp, &why)) {
    return out + ",\"data\":{\"count\":" + U(s.data._length) + "}" + Invalid(why) + "}";
  }
  if (full) {
    out +=
        ",\"data\":" + Array(grid.cells.data(), grid.cells.size(), [](int8_t v) { return I(v); });
  } else {
    size_t unknown = 0, free = 0, occupied = 0;
    for (int8_t v : grid.cells) {
      unknown += v < 0;
      free += v >= 0 && v <= 25;
      occupied += v >= 65;
    }
    out += ",\"data\":{\"count\":" + U(grid.cells.size()) + ",\"hash\":\"" +
           HashHex(grid.cells.data(), grid.cells.size()) + "\",\"unknown\":" + U(unknown) +
           ",\"free\":" + U(free) + ",\"occupied\":" + U(occupied) + "}";
  }
  return out + "}";
}

std::string TfJson(const void* p, bool) {
  const auto& s = *static_cast<const tf2_msgs_msg_dds__TFMessage_*>(p);
  return "{\"transforms\":" +
         Array(
             s.transforms._buffer, s.transforms._length,
             [](const geometry_msgs_msg_dds__TransformStamped_& t) {
               const auto& tr = t.transform.translation;
               const auto& q = t.transform.rotation;
               return "{\"header\":{\"stamp\":" + RosTimeJson(t.header.stamp) +
                      ",\"frame_id\":" + J(t.header.frame_id) +
                      "},\"child_frame_id\":" + J(t.child_frame_id) + ",\"translation\":[" +
                      N(tr.x) + "," + N(tr.y) + "," + N(tr.z) + "],\"rotation\":[" + N(q.x) + "," +
                      N(q.y) + "," + N(q.z) + "," + N(q.w) + "],\"yaw\":" +
                      N(std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))) +
                      "}";
             }) +
         "}";
}

const std::map<std::string, SampleDecoder>& Decoders() {
  static const std::map<std::string, SampleDecoder> decoders{
      {"mapalign::wire::MapSample", {&mapalign_wire_MapSample_desc, MapJson}},
      {"mapalign::wire::ArrangementSample",
       {&mapalign_wire_ArrangementSample_desc, ArrangementSampleJson}},
      {"mapalign::wire::AlignmentRequest", {&mapalign_wire_AlignmentRequest_desc, RequestJson}},
      {"mapalign::wire::HypothesisBatch", {&mapalign_wire_HypothesisBatch_desc, BatchJson}},
      {"mapalign::wire::ScoreBatch", {&mapalign_wire_ScoreBatch_desc, ScoresJson}},
      {"mapalign::wire::AlignmentResultSample",
       {&mapalign_wire_AlignmentResultSample_desc, ResultJson}},
      {"mapalign::wire::ScorerStatus", {&mapalign_wire_ScorerStatus_desc, ScorerJson}},
      {"mapalign::wire::RobotMapSample", {&mapalign_wire_RobotMapSample_desc, RobotMapJson}},
      {"mapalign::wire::PlacementSample",
       {&mapalign_wire_PlacementSample_desc, PlacementSampleJson}},
      {"mapalign::wire::NodeStatus", {&mapalign_wire_NodeStatus_desc, StatusSampleJson}},
      {"nav_msgs::msg::dds_::OccupancyGrid_", {&nav_msgs_msg_dds__OccupancyGrid__desc, GridJson}},
      {"tf2_msgs::msg::dds_::TFMessage_", {&tf2_msgs_msg_dds__TFMessage__desc, TfJson}},
  };
  return decoders;
}

}  // namespace

const SampleDecoder* DecoderForType(const std::string& type_name) {
  const auto it = Decoders().find(type_name);
  return it == Decoders().end() ? nullptr : &it->second;
}

std::string TypeOfPipelineTopic(const std::string& topic) {
  try {
    return wire::DescriptorOf(topic)->m_typename;
  } catch (const Error&) {
    return "";
  }
}

std::string PlacementJson(const wire::PlacementRecord& p) {
  std::string out =
      "{\"robot\":" + JsonString(p.robot) + ",\"version\":\"" + Hex64(p.version) + "\"";
  out += ",\"stamp\":" + JsonNumber(p.stamp.sec + p.stamp.nanosec * 1e-9);
  out += ",\"status\":" + JsonString(p.status) + ",\"stale\":" + (p.stale ? "true" : "false");
  out += ",\"frame\":" + JsonString(p.frame) + ",\"frame_id\":" + JsonString(p.frame_id);
  out += ",\"matrix\":" + (p.status == "ok" ? MatrixJson(p.matrix) : std::string("null"));
  if (p.metric && p.status == "ok") {
    const auto& m = p.metric->m;
    out += ",\"metric\":{\"matrix\":" + MatrixJson(*p.metric) + ",\"x\":" + JsonNumber(m[2]) +
           ",\"y\":" + JsonNumber(m[5]) +
           ",\"yaw\":" + JsonNumber(std::atan2(m[3] - m[1], m[0] + m[4])) +
           ",\"scale\":" + JsonNumber(std::hypot(m[0] + m[4], m[3] - m[1]) / 2) + "}";
  } else {
    out += ",\"metric\":null";
  }
  out += ",\"score\":" + JsonNumber(p.score) + ",\"confidence\":" + JsonNumber(p.confidence) +
         ",\"reason\":" + JsonString(p.reason) + "}";
  return out;
}

std::string NodeStatusJson(const wire::NodeStatusRecord& s) {
  std::string out = "{\"node_id\":" + J(s.node_id) + ",\"kind\":" + J(s.kind) +
                    ",\"host\":" + J(s.host) + ",\"pid\":" + I(s.pid) +
                    ",\"version\":" + J(s.version) + ",\"config_hash\":\"" + Hex64(s.config_hash) +
                    "\",\"uptime_s\":" + N(s.uptime_s) + ",\"capacity\":" + U(s.capacity) +
                    ",\"load\":" + U(s.load) + ",\"jobs_in_flight\":" + U(s.jobs_in_flight);
  out += ",\"oldest_jobs\":" + Array(s.oldest_jobs.data(), s.oldest_jobs.size(), [](const auto& j) {
           return "{\"job_id\":" + J(j.first) + ",\"age_s\":" + N(j.second) + "}";
         });
  out +=
      ",\"results_per_min\":" + N(s.results_per_min) + ",\"results_total\":" + U(s.results_total);
  uint64_t dropped = 0;
  for (const auto& d : s.drops) dropped += d.count;
  out += ",\"dropped\":" + U(dropped) +
         ",\"drops\":" + Array(s.drops.data(), s.drops.size(), [](const wire::DropCounter& d) {
           return "{\"topic\":" + J(d.topic) + ",\"reason\":" + J(d.reason) +
                  ",\"count\":" + U(d.count) + "}";
         });
  return out + "}";
}

std::string HashHex(const void* data, size_t size) {
  uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return Hex64(h);
}

std::string Hex64(uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string PrettyJson(const std::string& json) {
  std::string out;
  int depth = 0;
  bool in_string = false;
  auto newline = [&](int d) {
    out += '\n';
    out.append(2 * static_cast<size_t>(std::max(d, 0)), ' ');
  };
  // An array of numbers only (no nested object or array, no string) stays on one line.
  auto flat_array = [&](size_t open) {
    bool str = false;
    for (size_t k = open + 1; k < json.size(); ++k) {
      const char c = json[k];
      if (str) {
        if (c == '\\')
          ++k;
        else if (c == '"')
          str = false;
        continue;
      }
      if (c == '"' || c == '[' || c == '{') return false;
      if (c == ']') return true;
    }
    return false;
  };
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < json.size())
        out += json[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        out += c;
        break;
      case '[':
        if (flat_array(i)) {
          const size_t end = json.find(']', i);
          for (size_t k = i; k <= end; ++k) {
            out += json[k];
            if (json[k] == ',') out += ' ';
          }
          i = end;
          break;
        }
        [[fallthrough]];
      case '{':
        out += c;
        if (i + 1 < json.size() && (json[i + 1] == '}' || json[i + 1] == ']')) {
          out += json[++i];
          break;
        }
        newline(++depth);
        break;
      case '}':
      case ']':
        newline(--depth);
        out += c;
        break;
      case ',':
        out += c;
        newline(depth);
        break;
      case ':':
        out += ": ";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace mapalign::cli
