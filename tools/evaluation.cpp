#include "evaluation.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace mapalign::cli {
namespace {

using google::protobuf::Struct;
using google::protobuf::Value;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw Error(Error::Kind::kInput, path + ": " + what);
}

const Value& Field(const Struct& s, const std::string& name, const std::string& path,
                   const std::string& where) {
  const auto it = s.fields().find(name);
  if (it == s.fields().end()) Fail(path, where + " has no \"" + name + "\"");
  return it->second;
}

std::string StringField(const Struct& s, const std::string& name, const std::string& path,
                        const std::string& where) {
  const Value& v = Field(s, name, path, where);
  if (v.kind_case() != Value::kStringValue) Fail(path, where + "." + name + " is not a string");
  return v.string_value();
}

double NumberField(const Struct& s, const std::string& name, const std::string& path,
                   const std::string& where) {
  const Value& v = Field(s, name, path, where);
  if (v.kind_case() != Value::kNumberValue) Fail(path, where + "." + name + " is not a number");
  return v.number_value();
}

std::vector<Point> PointsField(const Struct& s, const std::string& name, const std::string& path,
                               const std::string& where) {
  const Value& v = Field(s, name, path, where);
  if (v.kind_case() != Value::kListValue) Fail(path, where + "." + name + " is not a list");
  std::vector<Point> out;
  for (const Value& item : v.list_value().values()) {
    if (item.kind_case() != Value::kListValue || item.list_value().values_size() != 2 ||
        item.list_value().values(0).kind_case() != Value::kNumberValue ||
        item.list_value().values(1).kind_case() != Value::kNumberValue) {
      Fail(path, where + "." + name + " holds an entry that is not [x, y]");
    }
    out.push_back(
        {item.list_value().values(0).number_value(), item.list_value().values(1).number_value()});
  }
  return out;
}

std::string Fixed(double v, int width, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%*.*f", width, decimals, v);
  return buffer;
}

std::string Optional(const std::optional<double>& v, int width = 8, int decimals = 1) {
  if (v) return Fixed(*v, width, decimals);
  return std::string(static_cast<size_t>(width) - 1, ' ') + "-";
}

std::string RightAlign(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

std::string LeftAlign(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}

std::string Cell(int ok, int n) {
  if (n == 0) return "      -      ";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%5.1f%% (%d/%d)", 100.0 * ok / n, ok, n);
  return buffer;
}

}  // namespace

std::string GroundTruth::MapPath(const std::string& name) const {
  const auto it = maps.find(name);
  if (it == maps.end())
    throw Error(Error::Kind::kInput, "ground truth names no map \"" + name + "\"");
  // As os.path.join in evaluate.py: an absolute path stands on its own.
  if (!it->second.empty() && it->second[0] == '/') return it->second;
  return dir + "/" + it->second;
}

GroundTruth LoadGroundTruth(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) Fail(path, "cannot read ground-truth file");
  std::stringstream text;
  text << file.rdbuf();
  Struct root;
  const auto status = google::protobuf::util::JsonStringToMessage(text.str(), &root);
  if (!status.ok()) Fail(path, "not valid JSON (" + status.ToString() + ")");

  GroundTruth gt;
  const size_t slash = path.find_last_of('/');
  gt.dir = slash == std::string::npos ? "." : path.substr(0, slash);
  if (gt.dir.empty()) gt.dir = "/";
  const Value& maps = Field(root, "maps", path, "the file");
  if (maps.kind_case() != Value::kStructValue) Fail(path, "\"maps\" is not an object");
  for (const auto& [name, v] : maps.struct_value().fields()) {
    if (v.kind_case() != Value::kStringValue) Fail(path, "maps." + name + " is not a string");
    gt.maps[name] = v.string_value();
  }
  const Value& pairs = Field(root, "pairs", path, "the file");
  if (pairs.kind_case() != Value::kStructValue) Fail(path, "\"pairs\" is not an object");
  for (const auto& [key, v] : pairs.struct_value().fields()) {
    if (v.kind_case() != Value::kStructValue) Fail(path, "pairs." + key + " is not an object");
    const Struct& p = v.struct_value();
    const std::string where = "pairs[\"" + key + "\"]";
    GtPair pair;
    pair.src = StringField(p, "src", path, where);
    pair.dst = StringField(p, "dst", path, where);
    pair.env = StringField(p, "env", path, where);
    pair.kind = StringField(p, "kind", path, where);
    pair.n_keypoints = static_cast<int>(NumberField(p, "n_keypoints", path, where));
    pair.rms_residual = NumberField(p, "rms_residual", path, where);
    pair.src_keypoints = PointsField(p, "src_keypoints", path, where);
    pair.dst_keypoints = PointsField(p, "dst_keypoints", path, where);
    if (pair.src_keypoints.size() != pair.dst_keypoints.size() || pair.src_keypoints.empty()) {
      Fail(path, where + " has unequal or empty keypoint lists");
    }
    gt.pairs.push_back(std::move(pair));
  }
  return gt;
}

std::vector<GtPair> SelectPairs(const GroundTruth& gt, const std::string& which) {
  std::vector<GtPair> out;
  for (const GtPair& p : gt.pairs) {
    if (p.kind == "sensor->layout" && (which == "all" || which == "sensor-layout")) {
      out.push_back(p);
    } else if (p.kind == "sensor->sensor" && (which == "all" || which == "sensor-sensor")) {
      if (p.src < p.dst) out.push_back(p);
    } else if (which == "all" && p.kind != "sensor->layout" && p.kind != "sensor->sensor") {
      out.push_back(p);  // other kinds (e.g. bench/make_pairs' furnished->layout), as given
    }
  }
  std::sort(out.begin(), out.end(), [](const GtPair& a, const GtPair& b) {
    return std::make_tuple(a.kind != "sensor->layout", a.env, a.src, a.dst) <
           std::make_tuple(b.kind != "sensor->layout", b.env, b.src, b.dst);
  });
  return out;
}

Verdict Judge(const GtPair& p, const std::optional<Transform>& estimate) {
  Verdict v;
  v.src = p.src;
  v.dst = p.dst;
  v.env = p.env;
  v.kind = p.kind;
  v.n = p.n_keypoints;
  v.e_gt = p.rms_residual;
  const size_t n = p.dst_keypoints.size();
  double cx = 0, cy = 0;
  for (const Point& d : p.dst_keypoints) {
    cx += d.x;
    cy += d.y;
  }
  cx /= n;
  cy /= n;
  double sq = 0;
  for (const Point& d : p.dst_keypoints) sq += (d.x - cx) * (d.x - cx) + (d.y - cy) * (d.y - cy);
  v.r_d = std::sqrt(sq / n);
  v.tol = std::hypot(kRho * v.r_d, kKappa * v.e_gt);
  if (!estimate) {
    v.how = "null";
    return v;
  }
  const auto& m = estimate->m;
  const double det = m[0] * m[4] - m[1] * m[3];
  bool finite = true;
  for (double x : m) finite = finite && std::isfinite(x);
  if (!finite || std::abs(det) < 1e-12) {
    v.how = "invalid";
    return v;
  }
  double err = 0;
  for (size_t i = 0; i < n; ++i) {
    const Point q = estimate->Apply(p.src_keypoints[i]);
    const double dx = q.x - p.dst_keypoints[i].x, dy = q.y - p.dst_keypoints[i].y;
    err += dx * dx + dy * dy;
  }
  const double e = std::sqrt(err / n);
  if (!std::isfinite(e)) return v;
  v.e = e;
  v.excess = std::sqrt(std::max(e * e - v.e_gt * v.e_gt, 0.0));
  v.score = *v.excess / v.tol;
  v.success = *v.excess <= v.tol;
  return v;
}

std::string Report(const std::vector<Verdict>& rows, bool quiet, const std::string& extra) {
  std::string out;
  if (!quiet) {
    out += RightAlign("src", 10) + " " + RightAlign("dst", 11) + " " + RightAlign("n", 3) + " " +
           RightAlign("e_gt", 6) + " " + RightAlign("r_d", 6) + " " + RightAlign("tol", 6) + " " +
           RightAlign("e", 8) + " " + RightAlign("excess", 8) + " " + RightAlign("score", 6) +
           "  verdict\n";
    for (const Verdict& r : rows) {
      std::string verdict = r.success ? "OK" : (r.score && *r.score <= kCoarse ? "FAIL~" : "FAIL");
      if (!r.how.empty()) verdict += " (" + r.how + ")";
      char n[16];
      std::snprintf(n, sizeof(n), "%3d", r.n);
      out += RightAlign(r.src, 10) + " " + RightAlign(r.dst, 11) + " " + n + " " +
             Fixed(r.e_gt, 6, 1) + " " + Fixed(r.r_d, 6, 0) + " " + Fixed(r.tol, 6, 1) + " " +
             Optional(r.e) + " " + Optional(r.excess) + " " + Optional(r.score, 6, 2) + "  " +
             (r.seconds ? LeftAlign(verdict, 14) + Fixed(*r.seconds, 7, 3) + " s" : verdict) + "\n";
    }
    out += "\n";
  }
  // (kind, env) -> (ok, n), strict and with coarse counted.
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> strict, coarse;
  for (const Verdict& r : rows) {
    const bool hit_coarse = r.success || (r.score && *r.score <= kCoarse);
    for (const std::string& env : {r.env, std::string("total")}) {
      auto& s = strict[{r.kind, env}];
      s.first += r.success;
      s.second += 1;
      auto& c = coarse[{r.kind, env}];
      c.first += hit_coarse;
      c.second += 1;
    }
  }
  // Columns: the environments present (the Halmstad ones under their usual labels), then the
  // total; rows: the kinds present, sensor->layout first.
  const std::map<std::string, std::string> labels = {
      {"E5", "HH_E5"}, {"F5", "HH_F5"}, {"HIH", "HIH"}, {"KPT4A", "KPT"}};
  // With any Halmstad pair, all four Halmstad columns come first (as evaluate.py prints them,
  // "-" when empty).
  std::vector<std::pair<std::string, std::string>> env_cols, others;
  std::vector<std::string> kinds;
  bool halmstad = false;
  for (const Verdict& r : rows) {
    halmstad = halmstad || labels.count(r.env);
    if (!labels.count(r.env) && std::none_of(others.begin(), others.end(),
                                             [&](const auto& c) { return c.first == r.env; })) {
      others.emplace_back(r.env, r.env);
    }
    if (std::find(kinds.begin(), kinds.end(), r.kind) == kinds.end()) kinds.push_back(r.kind);
  }
  if (halmstad) env_cols.assign(labels.begin(), labels.end());
  std::sort(others.begin(), others.end());
  env_cols.insert(env_cols.end(), others.begin(), others.end());
  env_cols.emplace_back("total", "total");
  std::sort(kinds.begin(), kinds.end(), [](const std::string& a, const std::string& b) {
    return std::make_pair(a != "sensor->layout", a) < std::make_pair(b != "sensor->layout", b);
  });
  out += std::string(28, ' ');
  for (const auto& col : env_cols) out += RightAlign(col.second, 17);
  out += "\n";
  for (const auto* table : {&strict, &coarse}) {
    const std::string label = table == &strict ? "" : " coarse<=1.5";
    for (const std::string& k : kinds) {
      out += LeftAlign(k + label, 28);
      for (const auto& col : env_cols) {
        const auto it = table->find({k, col.first});
        const auto cell = it == table->end() ? std::make_pair(0, 0) : it->second;
        out += RightAlign(Cell(cell.first, cell.second), 17);
      }
      out += "\n";
    }
  }
  out += extra;
  std::string last;
  for (const std::string& k : kinds) {
    const auto cell = strict.at({k, "total"});
    char buffer[128];
    std::snprintf(buffer, sizeof(buffer), "%s %d/%d %.1f%%", k.c_str(), cell.first, cell.second,
                  100.0 * cell.first / cell.second);
    if (!last.empty()) last += " ; ";
    last += buffer;
  }
  return out + last + "\n";
}

}  // namespace mapalign::cli
