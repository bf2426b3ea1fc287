#include "result_json.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>

namespace mapalign::cli {
namespace {

std::string PointJson(const Point& p) {
  return "[" + JsonNumber(p.x) + "," + JsonNumber(p.y) + "]";
}

std::string SegmentJson(const Segment& s) {
  return "[" + JsonNumber(s.a.x) + "," + JsonNumber(s.a.y) + "," + JsonNumber(s.b.x) + "," +
         JsonNumber(s.b.y) + "]";
}

template <typename T, typename F>
std::string ArrayJson(const T& items, F item_json) {
  std::string out = "[";
  bool first = true;
  for (const auto& item : items) {
    if (!first) out += ",";
    first = false;
    out += item_json(item);
  }
  return out + "]";
}

// The indices of a face's open box sides (Face::open_sides), ascending.
std::vector<int> OpenSideList(const Face& f) {
  std::vector<int> out;
  for (int s = 0; s < 4; ++s) {
    if (f.open_sides & (1u << s)) out.push_back(s);
  }
  return out;
}

}  // namespace

std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string MatrixJson(const Transform& t) {
  const auto& m = t.m;
  return "[[" + JsonNumber(m[0]) + "," + JsonNumber(m[1]) + "," + JsonNumber(m[2]) + "],[" +
         JsonNumber(m[3]) + "," + JsonNumber(m[4]) + "," + JsonNumber(m[5]) + "],[0,0,1]]";
}

std::optional<MetricTransform> ResultMaps::Metric(const AlignmentResult& r) const {
  if (!r.aligned || !src_frame || !dst_frame) return std::nullopt;
  return ToMetric(r.transform, *src_frame, src_height, *dst_frame, dst_height);
}

FrameNames ParseFrames(const std::string& flag) {
  if (flag.empty()) return {};
  const size_t comma = flag.find(',');
  FrameNames names{flag.substr(0, comma), comma == std::string::npos ? "" : flag.substr(comma + 1)};
  if (names.src.empty() || names.dst.empty() || names.dst.find(',') != std::string::npos) {
    throw Error(Error::Kind::kUsage, "--frames takes SRC_FRAME,DST_FRAME, got '" + flag + "'");
  }
  return names;
}

ResultMaps MapsOf(const LoadedMap& src, const LoadedMap& dst, const FrameNames& names) {
  ResultMaps maps;
  maps.src = src.path;
  maps.dst = dst.path;
  maps.src_frame = src.frame;
  maps.dst_frame = dst.frame;
  maps.src_height = src.image.height;
  maps.dst_height = dst.image.height;
  if (maps.src_frame && !names.src.empty()) maps.src_frame->frame_id = names.src;
  if (maps.dst_frame && !names.dst.empty()) maps.dst_frame->frame_id = names.dst;
  return maps;
}

std::string AlignmentJson(const AlignmentResult& r, const ResultMaps& maps) {
  std::string out = "{";
  out += "\"status\":" + JsonString(r.aligned ? "ok" : "no_alignment");
  out += ",\"reason\":" + JsonString(r.reason);
  out += ",\"src\":" + JsonString(maps.src);
  out += ",\"dst\":" + JsonString(maps.dst);
  if (r.aligned || r.has_estimate) {
    const Similarity s = ToSimilarity(r.transform);
    out += ",\"matrix\":" + MatrixJson(r.transform);
    out += ",\"similarity\":{\"scale\":" + JsonNumber(s.scale) +
           ",\"rotation_deg\":" + JsonNumber(s.rotation_deg) + ",\"tx\":" + JsonNumber(s.tx) +
           ",\"ty\":" + JsonNumber(s.ty) + "}";
  } else {
    out += ",\"matrix\":null,\"similarity\":null";
  }
  if (maps.src_frame && maps.dst_frame) {
    if (const std::optional<MetricTransform> m = maps.Metric(r)) {
      out += ",\"metric\":{\"src_frame\":" + JsonString(maps.src_frame->frame_id) +
             ",\"dst_frame\":" + JsonString(maps.dst_frame->frame_id) +
             ",\"matrix\":" + MatrixJson(m->matrix) + ",\"x\":" + JsonNumber(m->x) +
             ",\"y\":" + JsonNumber(m->y) + ",\"yaw\":" + JsonNumber(m->yaw) +
             ",\"scale\":" + JsonNumber(m->scale) + "}";
    } else {
      out += ",\"metric\":null";
    }
  }
  out += ",\"score\":" + JsonNumber(r.score);
  out += ",\"confidence\":" + JsonNumber(r.confidence);
  out += ",\"hypothesis_id\":" + std::to_string(r.hypothesis_id);
  out += ",\"hypotheses\":{\"generated\":" + std::to_string(r.hypotheses_generated) +
         ",\"kept\":" + std::to_string(r.hypotheses_kept) +
         ",\"scored\":" + std::to_string(r.hypotheses_scored) + "}";
  out += ",\"faces\":{\"src\":" + std::to_string(r.src_faces) +
         ",\"dst\":" + std::to_string(r.dst_faces) + "}";
  const StageTimes& t = r.times;
  out += ",\"times_ms\":{\"interpret_src\":" + JsonNumber(t.interpret_src_ms) +
         ",\"interpret_dst\":" + JsonNumber(t.interpret_dst_ms) +
         ",\"hypothesize\":" + JsonNumber(t.hypothesize_ms) +
         ",\"score\":" + JsonNumber(t.score_ms) + ",\"select\":" + JsonNumber(t.select_ms) +
         ",\"total\":" + JsonNumber(t.total_ms) + "}";
  return out + "}";
}

proto::AlignmentRecord AlignmentRecordOf(const AlignmentResult& r, const ResultMaps& maps) {
  proto::AlignmentRecord record;
  record.set_status(r.aligned ? "ok" : "no_alignment");
  record.set_reason(r.reason);
  record.set_src(maps.src);
  record.set_dst(maps.dst);
  if (const std::optional<MetricTransform> m = maps.Metric(r)) {
    auto* metric = record.mutable_metric();
    metric->set_src_frame(maps.src_frame->frame_id);
    metric->set_dst_frame(maps.dst_frame->frame_id);
    for (double v : m->matrix.m) metric->add_matrix(v);
    for (double v : {0.0, 0.0, 1.0}) metric->add_matrix(v);
    metric->set_x(m->x);
    metric->set_y(m->y);
    metric->set_yaw(m->yaw);
    metric->set_scale(m->scale);
  }
  record.set_confidence(r.confidence);
  if (r.aligned || r.has_estimate) {
    for (double v : r.transform.m) record.add_matrix(v);
    for (double v : {0.0, 0.0, 1.0}) record.add_matrix(v);
    const Similarity s = ToSimilarity(r.transform);
    auto* sim = record.mutable_similarity();
    sim->set_scale(s.scale);
    sim->set_rotation_deg(s.rotation_deg);
    sim->set_tx(s.tx);
    sim->set_ty(s.ty);
  }
  record.set_score(r.score);
  record.set_hypothesis_id(r.hypothesis_id);
  record.set_hypotheses_generated(r.hypotheses_generated);
  record.set_hypotheses_kept(r.hypotheses_kept);
  record.set_hypotheses_scored(r.hypotheses_scored);
  record.set_src_faces(r.src_faces);
  record.set_dst_faces(r.dst_faces);
  auto* t = record.mutable_times_ms();
  t->set_interpret_src_ms(r.times.interpret_src_ms);
  t->set_interpret_dst_ms(r.times.interpret_dst_ms);
  t->set_hypothesize_ms(r.times.hypothesize_ms);
  t->set_score_ms(r.times.score_ms);
  t->set_select_ms(r.times.select_ms);
  t->set_total_ms(r.times.total_ms);
  return record;
}

std::string AlignmentRecordJson(const AlignmentResult& r, const ResultMaps& maps) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  const auto status =
      google::protobuf::util::MessageToJsonString(AlignmentRecordOf(r, maps), &out, options);
  if (!status.ok()) throw Error(Error::Kind::kInternal, "result record: " + status.ToString());
  return out;
}

std::string ArrangementJson(const Arrangement& a, const std::string& map_path) {
  std::string out = "{";
  out += "\"map\":" + JsonString(map_path);
  out += ",\"width\":" + std::to_string(a.image_width);
  out += ",\"height\":" + std::to_string(a.image_height);
  out += ",\"orientations_deg\":" + ArrayJson(a.orientations_deg, JsonNumber);
  out += ",\"lines\":" + ArrayJson(a.lines, SegmentJson);
  out += ",\"walls\":" + ArrayJson(a.walls, SegmentJson);
  out +=
      ",\"faces\":" + ArrayJson(a.faces, [](const Face& f) {
        return "{\"polygon\":" + ArrayJson(f.polygon, PointJson) + ",\"holes\":" +
               ArrayJson(f.holes, [](const Polygon& h) { return ArrayJson(h, PointJson); }) +
               ",\"area\":" + JsonNumber(f.area) + ",\"occupancy\":" + JsonNumber(f.occupancy) +
               ",\"center\":" + PointJson(f.center) + ",\"ombb\":" + ArrayJson(f.ombb, PointJson) +
               ",\"weight\":" + JsonNumber(f.area_weight) +
               ",\"neighbors\":" + ArrayJson(f.neighbors, [](int n) { return std::to_string(n); }) +
               ",\"open_sides\":" +
               ArrayJson(OpenSideList(f), [](int n) { return std::to_string(n); }) + "}";
      });
  out += ",\"wall_points\":" + std::to_string(a.wall_points.size());
  out += ",\"free_points\":" + std::to_string(a.free_points.size());
  out += ",\"open_space_median_px\":" + JsonNumber(a.detail.open_space_median_px);
  return out + "}";
}

}  // namespace mapalign::cli
