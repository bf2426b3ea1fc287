#include "mapalign/wire/convert.h"

#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>

#include "mapalign/wire/node.h"

namespace mapalign::wire {
namespace {

std::mutex drop_mutex;
std::map<std::string, uint64_t>& DropCounts() {
  static std::map<std::string, uint64_t> counts;
  return counts;
}
// By topic, then reason (DropReason).
std::map<std::string, std::map<std::string, uint64_t>>& DropReasons() {
  static std::map<std::string, std::map<std::string, uint64_t>> reasons;
  return reasons;
}
size_t reasons_counted = 0;
constexpr const char* kOtherReasons = "(other reasons)";

char* Str(const std::string& s) { return const_cast<char*>(s.c_str()); }

template <class Seq, class T>
void Borrow(Seq* seq, std::vector<T>& v) {
  seq->_maximum = seq->_length = static_cast<uint32_t>(v.size());
  seq->_buffer = v.empty() ? nullptr : v.data();
  seq->_release = false;
}

bool Finite(double v) { return std::isfinite(v); }

// Collects the first validation failure.
struct Checker {
  std::string* why;
  bool ok = true;
  bool operator()(bool condition, const std::string& message) {
    if (ok && !condition) {
      ok = false;
      *why = message;
    }
    return ok;
  }
};

bool GoodString(const char* s, uint32_t max, bool nonempty) {
  if (s == nullptr) return !nonempty;
  const size_t n = strnlen(s, static_cast<size_t>(max) + 1);
  return n <= max && (!nonempty || n > 0);
}

std::string S(const char* s) { return s ? std::string(s) : std::string(); }

mapalign_wire_Point2 P(Point p) { return {p.x, p.y}; }
Point P(const mapalign_wire_Point2& p) { return {p.x, p.y}; }
bool FiniteP(const mapalign_wire_Point2& p) { return Finite(p.x) && Finite(p.y); }

constexpr uint8_t kRawPixels = 0, kZlibPixels = 1;

// How far outside its image an arrangement's coordinates may lie, in image sizes (drawn walls
// reach past the raster; the interpreter clips lines to it).
constexpr double kReach = 4.0;
// Bounds of a hypothesis matrix's linear part and translation (see the batch check).
constexpr double kMaxLinear = 1e4, kMaxTranslation = 1e9;

// Occupancy maps are long runs of three gray levels: deflate shrinks a 1585 x 1585 map from
// 2.5 MB to tens of KB, which is what makes a map cheap to send to every interpreter.
std::vector<uint8_t> Deflate(const std::vector<uint8_t>& bytes) {
  uLongf size = compressBound(bytes.size());
  std::vector<uint8_t> out(size);
  if (compress2(out.data(), &size, bytes.data(), bytes.size(), 6) != Z_OK) {
    throw Error(Error::Kind::kInternal, "zlib: cannot compress");
  }
  out.resize(size);
  return out;
}

// Exactly `expected` bytes inflated from `data`; false when they are corrupt, fewer or more.
// Never writes past `expected` bytes.
bool Inflate(const uint8_t* data, uint32_t length, uint64_t expected, std::vector<uint8_t>* out,
             int* rc) {
  out->resize(expected);
  uLongf size = static_cast<uLongf>(expected);
  *rc = uncompress(out->data(), &size, data, length);
  return *rc == Z_OK && size == expected;
}

// The pixels of an encoded sample, exactly `expected` of them (the sample's width x height);
// false with the reason otherwise. Inflating never writes past `expected` bytes.
bool Decode(uint8_t encoding, const uint8_t* data, uint32_t length, uint64_t expected,
            std::vector<uint8_t>* pixels, std::string* why) {
  if (encoding == kRawPixels) {
    if (length != expected) {
      *why = std::to_string(length) + " pixels, width*height = " + std::to_string(expected);
      return false;
    }
    pixels->assign(data, data + length);
    return true;
  }
  if (encoding != kZlibPixels) {
    *why = "unknown pixel encoding " + std::to_string(encoding);
    return false;
  }
  int rc = Z_OK;
  if (!Inflate(data, length, expected, pixels, &rc)) {
    *why = rc == Z_BUF_ERROR ? "compressed pixels inflate to more than width*height"
                             : "compressed pixels are corrupt or fewer than width*height";
    return false;
  }
  return true;
}

}  // namespace

std::string DropReason(const std::string& why) {
  std::string out;
  const size_t n = std::min<size_t>(why.size(), 400);
  bool in_word = false;  // digits inside a word (XCDR1) stay; "10x20" is two numbers
  for (size_t i = 0; i < n;) {
    const auto c = static_cast<unsigned char>(why[i]);
    if (c == '\'') {  // a quoted id
      const size_t end = why.find('\'', i + 1);
      out += "'*'";
      i = end == std::string::npos ? n : end + 1;
      in_word = false;
    } else if (c == '@') {  // an arrangement key's hashes: @0123abcd/4567ef01
      out += "@*";
      for (++i; i < n && (std::isxdigit(static_cast<unsigned char>(why[i])) || why[i] == '/');) ++i;
      in_word = false;
    } else if (std::isdigit(c) && !in_word) {
      out += 'N';
      while (i < n && (std::isdigit(static_cast<unsigned char>(why[i])) || why[i] == '.')) ++i;
    } else {
      // A word starts with a letter after something that is neither a letter nor a digit.
      if (std::isalpha(c)) {
        in_word = in_word || i == 0 || !std::isalnum(static_cast<unsigned char>(why[i - 1]));
      } else if (!std::isdigit(c)) {
        in_word = false;
      }
      out += static_cast<char>(c);
      ++i;
    }
  }
  return out;
}

std::vector<DropCounter> DropCounters() {
  std::lock_guard<std::mutex> lock(drop_mutex);
  std::vector<DropCounter> all;
  for (const auto& [topic, reasons] : DropReasons()) {
    for (const auto& [reason, count] : reasons) all.push_back({topic, reason, count});
  }
  return all;
}

void Drop(const std::string& topic, const std::string& why) {
  uint64_t n;
  const std::string reason = DropReason(why);
  {
    std::lock_guard<std::mutex> lock(drop_mutex);
    n = ++DropCounts()[topic];
    std::map<std::string, uint64_t>& reasons = DropReasons()[topic];
    auto it = reasons.find(reason);
    if (it != reasons.end()) {
      ++it->second;
    } else if (reasons_counted < kMaxDropReasons) {
      reasons[reason] = 1;
      ++reasons_counted;
    } else {
      ++reasons[kOtherReasons];
    }
  }
  Log("dropped bad sample on " + topic + ": " + why +
      " (dropped on this topic: " + std::to_string(n) + ")");
}

uint64_t DroppedCount(const std::string& topic) {
  std::lock_guard<std::mutex> lock(drop_mutex);
  auto it = DropCounts().find(topic);
  return it == DropCounts().end() ? 0 : it->second;
}

// ---- maps
MapOut::MapOut(const std::string& map_id, uint64_t version, const MapImage& map) : id_(map_id) {
  s_.map_id = Str(id_);
  s_.version = version;
  s_.width = map.width;
  s_.height = map.height;
  s_.encoding = kZlibPixels;
  encoded_ = Deflate(map.pixels);
  Borrow(&s_.pixels, encoded_);
  for (const Segment& w : map.drawn_walls) drawn_walls_.push_back({P(w.a), P(w.b)});
  Borrow(&s_.drawn_walls, drawn_walls_);
}

bool FromWire(const mapalign_wire_MapSample& s, const Limits& limits, MapImage* out,
              std::string* why, uint64_t* content_version) {
  Checker c{why};
  c(GoodString(s.map_id, limits.max_string, true), "map_id empty or too long");
  const std::string id = S(s.map_id).substr(0, 64);
  c(s.width > 0 && s.height > 0, "map '" + id + "': size " + std::to_string(s.width) + "x" +
                                     std::to_string(s.height) + " is not positive");
  if (!c.ok) return false;
  const uint64_t n = static_cast<uint64_t>(s.width) * static_cast<uint64_t>(s.height);
  c(n <= limits.max_pixels, "map '" + id + "': " + std::to_string(n) + " pixels exceed the limit " +
                                std::to_string(limits.max_pixels));
  c(Finite(s.resolution) && Finite(s.origin_x) && Finite(s.origin_y),
    "map '" + id + "': resolution/origin not finite");
  if (!c.ok) return false;
  MapImage m;
  m.width = s.width;
  m.height = s.height;
  std::string problem;
  if (!c(Decode(s.encoding, s.pixels._buffer, s.pixels._length, n, &m.pixels, &problem),
         "map '" + id + "': " + problem)) {
    return false;
  }
  if (!c(s.drawn_walls._length <= limits.max_points,
         "map '" + id + "': " + std::to_string(s.drawn_walls._length) + " drawn walls exceed " +
             std::to_string(limits.max_points))) {
    return false;
  }
  // Drawn walls may reach past the raster, but not absurdly: the interpreter clips lines to it.
  const double reach = 4.0 * std::max(s.width, s.height);
  auto near = [reach](const mapalign_wire_Point2& p) {
    return FiniteP(p) && std::fabs(p.x) <= reach && std::fabs(p.y) <= reach;
  };
  m.drawn_walls.reserve(s.drawn_walls._length);
  for (uint32_t i = 0; i < s.drawn_walls._length; ++i) {
    const auto& g = s.drawn_walls._buffer[i];
    if (!c(near(g.a) && near(g.b), "map '" + id + "': drawn wall " + std::to_string(i) +
                                       " not finite or far outside the map")) {
      return false;
    }
    m.drawn_walls.push_back({P(g.a), P(g.b)});
  }
  const uint64_t content = ContentVersion(m);
  if (content != s.version) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "': version %016llx is not the content's %016llx (FNV-1a 64 of width, height "
                  "and pixels, README \"Topics\")",
                  static_cast<unsigned long long>(s.version),
                  static_cast<unsigned long long>(content));
    *why = "map '" + id + text;
    if (content_version != nullptr) *content_version = content;
    return false;
  }
  *out = std::move(m);
  return true;
}

// ---- arrangements
namespace {
// A point as two numerators over one count, exactly: the same double division on the reader's
// side gives back the same bits. The smallest count in 1..255 that does; false when none does.
bool AsFractions(const Point& p, int32_t* x, int32_t* y, uint8_t* count) {
  for (int n = 1; n <= 255; ++n) {
    const double sx = p.x * n, sy = p.y * n;
    if (!(std::fabs(sx) < 2147483647.0 && std::fabs(sy) < 2147483647.0)) return false;
    // x * n of a mean of n pixels may round off the integer sum it came from: the nearest
    // integer is the candidate, and it counts only if dividing gives back the same bits.
    const auto kx = static_cast<int32_t>(std::lround(sx)),
               ky = static_cast<int32_t>(std::lround(sy));
    if (static_cast<double>(kx) / n != p.x || static_cast<double>(ky) / n != p.y) continue;
    *x = kx, *y = ky, *count = static_cast<uint8_t>(n);
    return true;
  }
  return false;
}
}  // namespace

// The PointSet record (IDL): 9 bytes, int32 little-endian deltas and the count.
constexpr size_t kPointRecord = 9;

void ArrangementOut::Encode(const std::vector<mapalign::Point>& in, Points* out) {
  std::vector<uint8_t> records;
  records.reserve(in.size() * kPointRecord);
  uint32_t last_x = 0, last_y = 0;
  for (const mapalign::Point& p : in) {
    int32_t x = 0, y = 0;
    uint8_t n = 0;
    if (!AsFractions(p, &x, &y, &n)) {
      *out = Points();
      for (const mapalign::Point& q : in) out->points.push_back(P(q));
      return;
    }
    // Deltas in unsigned arithmetic: they wrap, and unwrap exactly on the reader's side.
    const uint32_t dx = static_cast<uint32_t>(x) - last_x, dy = static_cast<uint32_t>(y) - last_y;
    last_x = static_cast<uint32_t>(x), last_y = static_cast<uint32_t>(y);
    for (const uint32_t v : {dx, dy}) {
      for (int b = 0; b < 4; ++b) records.push_back(static_cast<uint8_t>(v >> (8 * b)));
    }
    records.push_back(n);
  }
  out->count = static_cast<uint32_t>(in.size());
  if (!in.empty()) out->deflated = Deflate(records);
}

ArrangementOut::ArrangementOut(const ArrangementKey& key, const Arrangement& a, double interpret_ms)
    : id_(key.map_id) {
  orientations_ = a.orientations_deg;
  for (const auto& l : a.lines) lines_.push_back({P(l.a), P(l.b)});
  for (const auto& w : a.walls) walls_.push_back({P(w.a), P(w.b)});
  Encode(a.wall_points, &wall_points_);
  Encode(a.free_points, &free_points_);
  polygons_.resize(a.faces.size());
  hole_points_.resize(a.faces.size());
  holes_.resize(a.faces.size());
  neighbors_.resize(a.faces.size());
  faces_.resize(a.faces.size());
  for (size_t i = 0; i < a.faces.size(); ++i) {
    const Face& f = a.faces[i];
    for (const auto& p : f.polygon) polygons_[i].push_back(P(p));
    hole_points_[i].resize(f.holes.size());
    holes_[i].resize(f.holes.size());
    for (size_t h = 0; h < f.holes.size(); ++h) {
      for (const auto& p : f.holes[h]) hole_points_[i][h].push_back(P(p));
      Borrow(&holes_[i][h].points, hole_points_[i][h]);
    }
    neighbors_[i].assign(f.neighbors.begin(), f.neighbors.end());
    mapalign_wire_FaceWire& w = faces_[i];
    Borrow(&w.polygon, polygons_[i]);
    Borrow(&w.holes, holes_[i]);
    Borrow(&w.neighbors, neighbors_[i]);
    w.area = f.area;
    w.occupancy = f.occupancy;
    for (int k = 0; k < 4; ++k) w.ombb[k] = P(f.ombb[k]);
    w.center = P(f.center);
    w.area_weight = f.area_weight;
    w.open_sides = f.open_sides;
  }
  s_.version = key.version;
  s_.interpreter_config = key.interpreter_config;
  s_.image_width = a.image_width;
  s_.image_height = a.image_height;
  s_.interpret_ms = interpret_ms;
  Point();
}

ArrangementOut::ArrangementOut(const ArrangementKey& key, const std::string& error)
    : id_(key.map_id), error_(error) {
  s_.version = key.version;
  s_.interpreter_config = key.interpreter_config;
  Point();
}

void ArrangementOut::Point() {
  s_.map_id = Str(id_);
  s_.error = Str(error_);
  Borrow(&s_.orientations_deg, orientations_);
  Borrow(&s_.lines, lines_);
  Borrow(&s_.walls, walls_);
  Borrow(&s_.faces, faces_);
  for (auto [set, points] :
       {std::pair{&s_.wall_points, &wall_points_}, std::pair{&s_.free_points, &free_points_}}) {
    set->count = points->count;
    Borrow(&set->deflated, points->deflated);
    Borrow(&set->points, points->points);
  }
}

bool KeyFromWire(const mapalign_wire_ArrangementSample& s, const Limits& limits,
                 ArrangementKey* out, std::string* why) {
  Checker c{why};
  if (!c(GoodString(s.map_id, limits.max_string, true), "map_id empty or too long")) return false;
  *out = {S(s.map_id), s.version, s.interpreter_config};
  return true;
}

bool FromWire(const mapalign_wire_ArrangementSample& s, const Limits& limits, ArrangementIn* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.map_id, limits.max_string, true), "map_id empty or too long");
  c(GoodString(s.error, limits.max_string, false), "error text too long");
  if (!c.ok) return false;
  const std::string where = "arrangement '" + S(s.map_id).substr(0, 64) + "'";
  out->key = {S(s.map_id), s.version, s.interpreter_config};
  out->error = S(s.error);
  out->interpret_ms = Finite(s.interpret_ms) ? s.interpret_ms : 0;
  out->arrangement = Arrangement();
  if (!out->error.empty()) return true;
  c(s.image_width > 0 && s.image_height > 0 &&
        static_cast<uint64_t>(s.image_width) * static_cast<uint64_t>(s.image_height) <=
            limits.max_pixels,
    where + ": image size out of range");
  c(s.faces._length <= limits.max_faces, where + ": too many faces");
  c(s.lines._length <= limits.max_points && s.walls._length <= limits.max_points &&
        s.orientations_deg._length <= 1000,
    where + ": too many lines/walls/orientations");
  c(Finite(s.interpret_ms), where + ": interpret_ms not finite");
  if (!c.ok) return false;
  // Every coordinate lies near the image: the stages size grids by the extent of what they
  // are given (a wall point at 1e12 made the refinement's point grid allocation throw).
  const double reach = kReach * std::max(s.image_width, s.image_height);
  auto near = [reach](const mapalign_wire_Point2& p) {
    return FiniteP(p) && std::fabs(p.x) <= reach && std::fabs(p.y) <= reach;
  };
  const std::string beyond =
      " not finite or beyond " + std::to_string(static_cast<int>(kReach)) + "x the image size";
  Arrangement a;
  a.image_width = s.image_width;
  a.image_height = s.image_height;
  for (uint32_t i = 0; i < s.orientations_deg._length; ++i) {
    const double v = s.orientations_deg._buffer[i];
    if (!c(Finite(v) && std::fabs(v) <= 360, where + ": orientation not finite or beyond 360"))
      return false;
    a.orientations_deg.push_back(v);
  }
  auto segments = [&](const dds_sequence_mapalign_wire_Segment2& seq, std::vector<Segment>* v,
                      const char* what) {
    v->reserve(seq._length);
    for (uint32_t i = 0; i < seq._length; ++i) {
      const auto& g = seq._buffer[i];
      if (!c(near(g.a) && near(g.b), where + ": " + what + beyond)) return false;
      v->push_back({P(g.a), P(g.b)});
    }
    return true;
  };
  if (!segments(s.lines, &a.lines, "line") || !segments(s.walls, &a.walls, "wall")) return false;
  // A PointSet (IDL): fractions or doubles, in order, never both.
  auto points = [&](const mapalign_wire_PointSet& set, std::vector<Point>* v, const char* what) {
    const uint32_t n = set.count;
    if (!c(n <= limits.max_points && set.points._length <= limits.max_points,
           where + ": too many " + what + "s") ||
        !c(n == 0 || set.points._length == 0,
           where + ": " + what + "s both as fractions and as points")) {
      return false;
    }
    std::vector<uint8_t> records;
    int rc = Z_OK;
    if (n > 0 &&
        !c(Inflate(set.deflated._buffer, set.deflated._length, n * kPointRecord, &records, &rc),
           where + ": " + what + "s: deflated records corrupt or not " + std::to_string(n) +
               " of 9 bytes")) {
      return false;
    }
    v->reserve(n + set.points._length);
    uint32_t x = 0, y = 0;
    for (uint32_t i = 0; i < n; ++i) {
      const uint8_t* r = records.data() + i * kPointRecord;
      uint32_t dx = 0, dy = 0;
      for (int b = 0; b < 4; ++b) {
        dx |= uint32_t(r[b]) << (8 * b);
        dy |= uint32_t(r[4 + b]) << (8 * b);
      }
      x += dx, y += dy;
      const uint8_t k = r[8];
      if (!c(k > 0, where + ": " + what + " with count 0")) return false;
      const mapalign_wire_Point2 p{static_cast<double>(static_cast<int32_t>(x)) / k,
                                   static_cast<double>(static_cast<int32_t>(y)) / k};
      if (!c(near(p), where + ": " + what + beyond)) return false;
      v->push_back(P(p));
    }
    for (uint32_t i = 0; i < set.points._length; ++i) {
      if (!c(near(set.points._buffer[i]), where + ": " + what + beyond)) return false;
      v->push_back(P(set.points._buffer[i]));
    }
    return true;
  };
  if (!points(s.wall_points, &a.wall_points, "wall point") ||
      !points(s.free_points, &a.free_points, "free point")) {
    return false;
  }
  const uint32_t nf = s.faces._length;
  uint64_t vertices = 0;
  for (uint32_t i = 0; i < nf; ++i) {
    const auto& w = s.faces._buffer[i];
    vertices += w.polygon._length;
    for (uint32_t h = 0; h < w.holes._length; ++h) vertices += w.holes._buffer[h].points._length;
  }
  if (!c(vertices <= limits.max_points, where + ": " + std::to_string(vertices) +
                                            " polygon vertices in all exceed " +
                                            std::to_string(limits.max_points))) {
    return false;
  }
  a.faces.resize(nf);
  for (uint32_t i = 0; i < nf; ++i) {
    const auto& w = s.faces._buffer[i];
    const std::string fw = where + " face " + std::to_string(i);
    c(w.polygon._length >= 3 && w.polygon._length <= limits.max_polygon_vertices,
      fw + ": polygon has " + std::to_string(w.polygon._length) + " vertices");
    c(Finite(w.area) && w.area >= 0 && w.area <= 4 * reach * reach,
      fw + ": area " + std::to_string(w.area) + " negative, not finite or beyond the image");
    // The interpreter makes weights area / kept area and occupancies fractions: [0, 1]. A
    // negative weight passed a finiteness check and made every scorer's ScoringContext throw.
    c(Finite(w.area_weight) && w.area_weight >= 0 && w.area_weight <= 1,
      fw + ": area_weight " + std::to_string(w.area_weight) + " not in [0, 1]");
    c(Finite(w.occupancy) && w.occupancy >= 0 && w.occupancy <= 1,
      fw + ": occupancy " + std::to_string(w.occupancy) + " not in [0, 1]");
    c(near(w.center), fw + ": center" + beyond);
    c(w.neighbors._length <= nf, fw + ": too many neighbors");
    c(w.open_sides < 16,
      fw + ": open_sides " + std::to_string(w.open_sides) + " names a box side beyond the 4th");
    if (!c.ok) return false;
    Face& f = a.faces[i];
    for (uint32_t k = 0; k < w.polygon._length; ++k) {
      if (!c(near(w.polygon._buffer[k]), fw + ": vertex" + beyond)) return false;
      f.polygon.push_back(P(w.polygon._buffer[k]));
    }
    for (uint32_t h = 0; h < w.holes._length; ++h) {
      const auto& ring = w.holes._buffer[h].points;
      const std::string hw = fw + " hole " + std::to_string(h);
      if (!c(ring._length >= 3 && ring._length <= limits.max_polygon_vertices,
             hw + ": outline has " + std::to_string(ring._length) + " vertices")) {
        return false;
      }
      Polygon hole;
      for (uint32_t k = 0; k < ring._length; ++k) {
        if (!c(near(ring._buffer[k]), hw + ": vertex" + beyond)) return false;
        hole.push_back(P(ring._buffer[k]));
      }
      f.holes.push_back(std::move(hole));
    }
    for (int k = 0; k < 4; ++k) {
      if (!c(near(w.ombb[k]), fw + ": ombb corner" + beyond)) return false;
      f.ombb[k] = P(w.ombb[k]);
    }
    for (uint32_t k = 0; k < w.neighbors._length; ++k) {
      const int32_t n = w.neighbors._buffer[k];
      if (!c(n >= 0 && static_cast<uint32_t>(n) < nf, fw + ": neighbor index out of range"))
        return false;
      f.neighbors.push_back(n);
    }
    f.area = w.area;
    f.occupancy = w.occupancy;
    f.center = P(w.center);
    f.area_weight = w.area_weight;
    f.open_sides = w.open_sides;
  }
  out->arrangement = std::move(a);
  return true;
}

// ---- requests
RequestOut::RequestOut(const Request& r) : r_(r) {
  s_.job_id = Str(r_.job_id);
  s_.src_map_id = Str(r_.src_map_id);
  s_.src_version = r_.src_version;
  s_.dst_map_id = Str(r_.dst_map_id);
  s_.dst_version = r_.dst_version;
  s_.config = Str(r_.config);
  s_.timeout_ms = r_.timeout_ms;
  s_.client = Str(r_.client);
}

bool FromWire(const mapalign_wire_AlignmentRequest& s, const Limits& limits, Request* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.job_id, limits.max_string, true), "job_id empty or too long");
  const std::string where = "request '" + S(s.job_id).substr(0, 64) + "'";
  c(GoodString(s.src_map_id, limits.max_string, true), where + ": src_map_id empty or too long");
  c(GoodString(s.dst_map_id, limits.max_string, true), where + ": dst_map_id empty or too long");
  c(GoodString(s.config, limits.max_config, false), where + ": config too long");
  c(GoodString(s.client, limits.max_string, false), where + ": client too long");
  c(s.timeout_ms > 0 && s.timeout_ms <= 24u * 3600 * 1000, where + ": timeout_ms out of range");
  if (!c.ok) return false;
  out->job_id = S(s.job_id);
  out->src_map_id = S(s.src_map_id);
  out->src_version = s.src_version;
  out->dst_map_id = S(s.dst_map_id);
  out->dst_version = s.dst_version;
  out->config = S(s.config);
  out->timeout_ms = s.timeout_ms;
  out->client = S(s.client);
  return true;
}

// ---- batches
BatchOut::BatchOut(const Batch& b) : b_(b) {
  const bool faces = b_.round == 0;
  if (b_.round == kRefineRound) start_scores_ = b_.start_scores;
  for (const Hypothesis& h : b_.hypotheses) {
    ids_.push_back(h.id);
    matrices_.insert(matrices_.end(), h.transform.m.begin(), h.transform.m.end());
    if (faces) {
      src_faces_.push_back(h.src_face);
      dst_faces_.push_back(h.dst_face);
    }
  }
  s_.job_id = Str(b_.job_id);
  s_.round = b_.round;
  s_.batch_index = b_.batch_index;
  s_.batch_count = b_.batch_count;
  s_.scorer_id = Str(b_.scorer_id);
  s_.attempt = b_.attempt;
  s_.src_map_id = Str(b_.src_map_id);
  s_.src_version = b_.src_version;
  s_.dst_map_id = Str(b_.dst_map_id);
  s_.dst_version = b_.dst_version;
  s_.src_interpreter_config = b_.src_interpreter_config;
  s_.dst_interpreter_config = b_.dst_interpreter_config;
  s_.generated = b_.generated;
  s_.hypothesize_ms = b_.hypothesize_ms;
  s_.error = Str(b_.error);
  Borrow(&s_.ids, ids_);
  Borrow(&s_.matrices, matrices_);
  Borrow(&s_.src_faces, src_faces_);
  Borrow(&s_.dst_faces, dst_faces_);
  Borrow(&s_.start_scores, start_scores_);
  s_.options = Str(b_.options);
  s_.incarnation = b_.incarnation;
  s_.slot = b_.slot;
}

bool FromWire(const mapalign_wire_HypothesisBatch& s, const Limits& limits, Batch* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.job_id, limits.max_string, true), "job_id empty or too long");
  const std::string where =
      "batch " + std::to_string(s.batch_index) + " of job '" + S(s.job_id).substr(0, 64) + "'";
  c(s.round <= kRefineRound, where + ": round " + std::to_string(s.round) + " is not 0 to 3");
  c(s.batch_count > 0 && s.batch_count <= limits.max_batch_count,
    where + ": batch_count out of range");
  c(s.batch_index < s.batch_count,
    where + ": batch_index >= batch_count " + std::to_string(s.batch_count));
  c(GoodString(s.scorer_id, limits.max_string, false), where + ": scorer_id too long");
  c(GoodString(s.src_map_id, limits.max_string, true) &&
        GoodString(s.dst_map_id, limits.max_string, true),
    where + ": map ids empty or too long");
  c(GoodString(s.error, limits.max_string, false), where + ": error too long");
  c(s.ids._length <= limits.max_batch, where + ": too many hypotheses");
  c(static_cast<uint64_t>(s.matrices._length) == 6ull * s.ids._length,
    where + ": " + std::to_string(s.matrices._length) + " matrix numbers for " +
        std::to_string(s.ids._length) + " hypotheses");
  const bool faces = s.round == 0;
  c(!faces || (s.src_faces._length == s.ids._length && s.dst_faces._length == s.ids._length),
    where + ": face index count differs from hypothesis count");
  c(Finite(s.hypothesize_ms), where + ": hypothesize_ms not finite");
  const bool refine = s.round == kRefineRound;
  c(s.start_scores._length == (refine ? s.ids._length : 0),
    where + ": " + std::to_string(s.start_scores._length) + " start scores for " +
        std::to_string(s.ids._length) + " hypotheses in round " + std::to_string(s.round));
  c(GoodString(s.options, limits.max_config, false), where + ": options too long");
  c(!refine || (s.options != nullptr && s.options[0] != '\0'),
    where + ": refinement batch without options");
  if (!c.ok) return false;
  Batch b;
  b.job_id = S(s.job_id);
  b.round = s.round;
  b.batch_index = s.batch_index;
  b.batch_count = s.batch_count;
  b.scorer_id = S(s.scorer_id);
  b.attempt = s.attempt;
  b.src_map_id = S(s.src_map_id);
  b.src_version = s.src_version;
  b.dst_map_id = S(s.dst_map_id);
  b.dst_version = s.dst_version;
  b.src_interpreter_config = s.src_interpreter_config;
  b.dst_interpreter_config = s.dst_interpreter_config;
  b.generated = s.generated;
  b.hypothesize_ms = s.hypothesize_ms;
  b.error = S(s.error);
  b.incarnation = s.incarnation;
  b.slot = s.slot;
  if (refine) {
    b.options = S(s.options);
    b.start_scores.resize(s.ids._length);
    for (uint32_t i = 0; i < s.ids._length; ++i) {
      if (!c(Finite(s.start_scores._buffer[i]), where + ": start score not finite")) return false;
      b.start_scores[i] = s.start_scores._buffer[i];
    }
  }
  b.hypotheses.resize(s.ids._length);
  for (uint32_t i = 0; i < s.ids._length; ++i) {
    Hypothesis& h = b.hypotheses[i];
    h.id = s.ids._buffer[i];
    for (int k = 0; k < 6; ++k) {
      const double v = s.matrices._buffer[6 * static_cast<size_t>(i) + k];
      // A hypothesis maps pixels to pixels with a scale near 1 (the hypothesizer rejects
      // scales outside [min_scale, max_scale]): bounded numbers keep every product finite.
      const double bound = k == 2 || k == 5 ? kMaxTranslation : kMaxLinear;
      if (!c(Finite(v) && std::fabs(v) <= bound,
             where + ": matrix of hypothesis " + std::to_string(h.id) + " not finite or huge"))
        return false;
      h.transform.m[k] = v;
    }
    if (i > 0 && !c(h.id > b.hypotheses[i - 1].id, where + ": ids not ascending")) return false;
    if (faces) {
      h.src_face = s.src_faces._buffer[i];
      h.dst_face = s.dst_faces._buffer[i];
      // -1 on both sides: a hypothesis from no face pair (the hypothesizer's wall profiles).
      const bool pair = h.src_face >= 0 && h.dst_face >= 0;
      if (!c(pair || (h.src_face == -1 && h.dst_face == -1), where + ": bad face index"))
        return false;
    }
  }
  *out = std::move(b);
  return true;
}

// ---- scores
ScoresOut::ScoresOut(const Scores& sc) : sc_(sc) {
  for (const MatchScore& m : sc_.scores) {
    ids_.push_back(m.hypothesis_id);
    values_.push_back(m.score);
  }
  for (const RefinedCandidate& r : sc_.refined) {
    ids_.push_back(r.hypothesis_id);
    values_.push_back(r.score);
    matrices_.insert(matrices_.end(), r.transform.m.begin(), r.transform.m.end());
    qualities_.push_back(r.quality);
    conflicts_.push_back(r.conflict);
  }
  s_.job_id = Str(sc_.job_id);
  s_.round = sc_.round;
  s_.batch_index = sc_.batch_index;
  s_.scorer_id = Str(sc_.scorer_id);
  s_.attempt = sc_.attempt;
  s_.incarnation = sc_.incarnation;
  s_.error = Str(sc_.error);
  Borrow(&s_.ids, ids_);
  Borrow(&s_.scores, values_);
  Borrow(&s_.refined_matrices, matrices_);
  Borrow(&s_.qualities, qualities_);
  Borrow(&s_.conflicts, conflicts_);
}

bool FromWire(const mapalign_wire_ScoreBatch& s, const Limits& limits, Scores* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.job_id, limits.max_string, true), "job_id empty or too long");
  const std::string where = "scores of batch " + std::to_string(s.batch_index) + " of job '" +
                            S(s.job_id).substr(0, 64) + "'";
  c(s.round >= 1 && s.round <= kRefineRound, where + ": round not 1, 2 or 3");
  c(GoodString(s.scorer_id, limits.max_string, true), where + ": scorer_id empty or too long");
  c(GoodString(s.error, limits.max_string, false), where + ": error too long");
  c(s.ids._length == s.scores._length && s.ids._length <= limits.max_batch,
    where + ": " + std::to_string(s.ids._length) + " ids, " + std::to_string(s.scores._length) +
        " scores");
  const bool refine = s.round == kRefineRound;
  const uint64_t n = refine ? s.ids._length : 0;
  c(s.refined_matrices._length == 6 * n && s.qualities._length == n && s.conflicts._length == n,
    where + ": " + std::to_string(s.refined_matrices._length) + " matrix numbers, " +
        std::to_string(s.qualities._length) + " qualities and " +
        std::to_string(s.conflicts._length) + " conflicts for " + std::to_string(n) +
        " refined candidates");
  if (!c.ok) return false;
  Scores sc;
  sc.job_id = S(s.job_id);
  sc.round = s.round;
  sc.batch_index = s.batch_index;
  sc.scorer_id = S(s.scorer_id);
  sc.attempt = s.attempt;
  sc.incarnation = s.incarnation;
  sc.error = S(s.error);
  if (refine) {
    sc.refined.resize(s.ids._length);
    for (uint32_t i = 0; i < s.ids._length; ++i) {
      RefinedCandidate& r = sc.refined[i];
      r.hypothesis_id = s.ids._buffer[i];
      r.score = s.scores._buffer[i];
      r.quality = s.qualities._buffer[i];
      r.conflict = s.conflicts._buffer[i];
      // A fraction: outside [0, 1] it would win every near-tie (or none).
      bool finite = Finite(r.score) && Finite(r.quality) && r.conflict >= 0 && r.conflict <= 1;
      for (int k = 0; k < 6; ++k) {
        r.transform.m[k] = s.refined_matrices._buffer[6 * static_cast<size_t>(i) + k];
        finite = finite && Finite(r.transform.m[k]) &&
                 std::fabs(r.transform.m[k]) <= (k == 2 || k == 5 ? kMaxTranslation : kMaxLinear);
      }
      if (!c(finite, where + ": refined candidate " + std::to_string(r.hypothesis_id) +
                         " not finite or huge"))
        return false;
    }
  } else {
    sc.scores.resize(s.ids._length);
    for (uint32_t i = 0; i < s.ids._length; ++i) {
      if (!c(Finite(s.scores._buffer[i]), where + ": score not finite")) return false;
      sc.scores[i] = {s.ids._buffer[i], s.scores._buffer[i]};
    }
  }
  *out = std::move(sc);
  return true;
}

// ---- results
namespace {
bool Failed(const std::string& status) { return status == "error" || status == "timeout"; }

mapalign_wire_ErrorKind KindToWire(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::kUsage:
      return mapalign_wire_ERROR_KIND_USAGE;
    case Error::Kind::kConfig:
      return mapalign_wire_ERROR_KIND_CONFIG;
    case Error::Kind::kInput:
      return mapalign_wire_ERROR_KIND_INPUT;
    case Error::Kind::kInternal:
      break;
  }
  return mapalign_wire_ERROR_KIND_INTERNAL;
}
}  // namespace

ResultOut::ResultOut(const Result& r) : r_(r) {
  const AlignmentResult& a = r_.result;
  s_.slot = r_.slot;
  s_.job_id = Str(r_.job_id);
  s_.status = Str(r_.status);
  s_.error = Str(r_.error);
  // Only a failed job has an error kind; only selection's answer has a matrix.
  const bool failed = Failed(r_.status);
  s_.error_kind = failed ? KindToWire(r_.error_kind) : mapalign_wire_ERROR_KIND_NONE;
  s_.aligned = a.aligned && !failed;
  s_.reason = Str(r_.result.reason);
  if (!failed) {
    s_.matrix._buffer = const_cast<double*>(r_.result.transform.m.data());
    s_.matrix._length = s_.matrix._maximum = 6;
    s_.matrix._release = false;
  }
  s_.score = a.score;
  s_.hypothesis_id = a.hypothesis_id;
  s_.hypotheses_generated = a.hypotheses_generated;
  s_.hypotheses_kept = a.hypotheses_kept;
  s_.hypotheses_scored = a.hypotheses_scored;
  s_.src_faces = a.src_faces;
  s_.dst_faces = a.dst_faces;
  const StageTimes& t = a.times;
  const double times[6] = {t.interpret_src_ms, t.interpret_dst_ms, t.hypothesize_ms,
                           t.score_ms,         t.select_ms,        t.total_ms};
  for (int k = 0; k < 6; ++k) s_.times_ms[k] = times[k];
  s_.scorers_used = r_.scorers_used;
  s_.client = Str(r_.client);
  s_.src_map_id = Str(r_.src_map_id);
  s_.src_version = r_.src_version;
  s_.dst_map_id = Str(r_.dst_map_id);
  s_.dst_version = r_.dst_version;
  s_.confidence = a.confidence;
  s_.has_estimate = a.has_estimate;
}

bool FromWire(const mapalign_wire_AlignmentResultSample& s, const Limits& limits, Result* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.job_id, limits.max_string, true), "job_id empty or too long");
  const std::string where = "result of job '" + S(s.job_id).substr(0, 64) + "'";
  const std::string status = GoodString(s.status, 32, true) ? S(s.status) : "";
  c(status == "ok" || status == "no_alignment" || status == "error" || status == "timeout",
    where + ": bad status");
  c(GoodString(s.error, limits.max_string, false) && GoodString(s.reason, limits.max_string, false),
    where + ": error/reason too long");
  c(GoodString(s.client, limits.max_string, false) &&
        GoodString(s.src_map_id, limits.max_string, false) &&
        GoodString(s.dst_map_id, limits.max_string, false),
    where + ": client or map ids too long");
  const bool failed = Failed(status);
  c(failed ? s.error_kind != mapalign_wire_ERROR_KIND_NONE
           : s.error_kind == mapalign_wire_ERROR_KIND_NONE,
    where + ": error_kind " + std::to_string(static_cast<int>(s.error_kind)) + " with status '" +
        status + "'");
  c(s.error_kind >= mapalign_wire_ERROR_KIND_NONE &&
        s.error_kind <= mapalign_wire_ERROR_KIND_INTERNAL,
    where + ": bad error_kind");
  c(s.matrix._length == (failed ? 0u : 6u), where + ": " + std::to_string(s.matrix._length) +
                                                " matrix numbers with status '" + status + "'");
  c(!(failed && s.aligned), where + ": aligned with status '" + status + "'");
  bool finite = Finite(s.score);
  for (int k = 0; k < 6; ++k) finite = finite && Finite(s.times_ms[k]);
  for (uint32_t k = 0; k < s.matrix._length && k < 6; ++k)
    finite = finite && Finite(s.matrix._buffer[k]);
  c(finite, where + ": numbers not finite");
  c(s.confidence >= 0 && s.confidence <= 1, where + ": confidence not in [0, 1]");
  if (!c.ok) return false;
  Result r;
  r.slot = s.slot;
  r.job_id = S(s.job_id);
  r.status = status;
  r.error = S(s.error);
  switch (s.error_kind) {
    case mapalign_wire_ERROR_KIND_USAGE:
      r.error_kind = Error::Kind::kUsage;
      break;
    case mapalign_wire_ERROR_KIND_CONFIG:
      r.error_kind = Error::Kind::kConfig;
      break;
    case mapalign_wire_ERROR_KIND_INPUT:
      r.error_kind = Error::Kind::kInput;
      break;
    default:  // NONE (status ok or no_alignment: not an error) and INTERNAL
      r.error_kind = Error::Kind::kInternal;
  }
  AlignmentResult& a = r.result;
  a.aligned = s.aligned;
  a.reason = S(s.reason);
  for (uint32_t k = 0; k < s.matrix._length; ++k) a.transform.m[k] = s.matrix._buffer[k];
  a.score = s.score;
  a.hypothesis_id = s.hypothesis_id;
  a.hypotheses_generated = s.hypotheses_generated;
  a.hypotheses_kept = s.hypotheses_kept;
  a.hypotheses_scored = s.hypotheses_scored;
  a.confidence = s.confidence;
  a.has_estimate = s.has_estimate;
  a.src_faces = s.src_faces;
  a.dst_faces = s.dst_faces;
  a.times = {s.times_ms[0], s.times_ms[1], s.times_ms[2],
             s.times_ms[3], s.times_ms[4], s.times_ms[5]};
  r.scorers_used = s.scorers_used;
  r.client = S(s.client);
  r.src_map_id = S(s.src_map_id);
  r.src_version = s.src_version;
  r.dst_map_id = S(s.dst_map_id);
  r.dst_version = s.dst_version;
  *out = std::move(r);
  return true;
}

// ---- scorers
ScorerOut::ScorerOut(const ScorerInfo& info) : i_(info) {
  s_.scorer_id = Str(i_.scorer_id);
  s_.host = Str(i_.host);
  s_.pid = i_.pid;
  s_.capacity = i_.capacity;
  s_.threads = i_.threads;
}

bool FromWire(const mapalign_wire_ScorerStatus& s, const Limits& limits, ScorerInfo* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.scorer_id, limits.max_string, true), "scorer_id empty or too long");
  const std::string where = "scorer '" + S(s.scorer_id).substr(0, 64) + "'";
  c(GoodString(s.host, limits.max_string, false), where + ": host too long");
  c(s.capacity >= 1 && s.capacity <= limits.max_capacity,
    where + ": capacity " + std::to_string(s.capacity) + " out of range");
  c(s.threads <= 1024, where + ": threads " + std::to_string(s.threads) + " out of range");
  if (!c.ok) return false;
  out->scorer_id = S(s.scorer_id);
  out->host = S(s.host);
  out->pid = s.pid;
  out->capacity = s.capacity;
  out->threads = s.threads;
  return true;
}

// ---- node status
NodeStatusOut::NodeStatusOut(const NodeStatusRecord& r) : r_(r) {
  s_.node_id = Str(r_.node_id);
  s_.kind = Str(r_.kind);
  s_.host = Str(r_.host);
  s_.pid = r_.pid;
  s_.version = Str(r_.version);
  s_.config_hash = r_.config_hash;
  s_.uptime_s = r_.uptime_s;
  s_.capacity = r_.capacity;
  s_.load = r_.load;
  s_.jobs_in_flight = r_.jobs_in_flight;
  for (const auto& [job, age] : r_.oldest_jobs) jobs_.push_back({Str(job), age});
  Borrow(&s_.oldest_jobs, jobs_);
  s_.results_per_min = r_.results_per_min;
  s_.results_total = r_.results_total;
  for (const DropCounter& d : r_.drops) drops_.push_back({Str(d.topic), Str(d.reason), d.count});
  Borrow(&s_.drops, drops_);
}

bool FromWire(const mapalign_wire_NodeStatus& s, const Limits& limits, NodeStatusRecord* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.node_id, limits.max_string, true), "node_id empty or too long");
  const std::string where = "status of '" + S(s.node_id).substr(0, 64) + "'";
  for (const char* text : {s.kind, s.host, s.version}) {
    c(GoodString(text, 256, false), where + ": kind/host/version too long");
  }
  c(s.oldest_jobs._length <= 1000 && s.drops._length <= 10000, where + ": too many entries");
  c(Finite(s.uptime_s) && Finite(s.results_per_min), where + ": numbers not finite");
  if (!c.ok) return false;
  NodeStatusRecord r;
  r.node_id = S(s.node_id);
  r.kind = S(s.kind);
  r.host = S(s.host);
  r.pid = s.pid;
  r.version = S(s.version);
  r.config_hash = s.config_hash;
  r.uptime_s = s.uptime_s;
  r.capacity = s.capacity;
  r.load = s.load;
  r.jobs_in_flight = s.jobs_in_flight;
  for (uint32_t i = 0; i < s.oldest_jobs._length; ++i) {
    const auto& j = s.oldest_jobs._buffer[i];
    if (!c(GoodString(j.job_id, limits.max_string, false) && Finite(j.age_s),
           where + ": job entry " + std::to_string(i) + " bad")) {
      return false;
    }
    r.oldest_jobs.emplace_back(S(j.job_id), j.age_s);
  }
  r.results_per_min = s.results_per_min;
  r.results_total = s.results_total;
  for (uint32_t i = 0; i < s.drops._length; ++i) {
    const auto& d = s.drops._buffer[i];
    if (!c(GoodString(d.topic, limits.max_string, false) &&
               GoodString(d.reason, limits.max_string, false),
           where + ": drop entry " + std::to_string(i) + " too long")) {
      return false;
    }
    r.drops.push_back({S(d.topic), S(d.reason), d.count});
  }
  *out = std::move(r);
  return true;
}

// ---- ROS 2 occupancy grids
OccupancyGridOut::OccupancyGridOut(const OccupancyGrid& grid, RosTime stamp)
    : frame_id_(grid.frame.frame_id) {
  s_.header.stamp = {stamp.sec, stamp.nanosec};
  s_.header.frame_id = Str(frame_id_);
  s_.info.map_load_time = s_.header.stamp;
  s_.info.resolution = static_cast<float>(grid.frame.resolution);
  s_.info.width = grid.width;
  s_.info.height = grid.height;
  s_.info.origin.position = {grid.frame.origin_x, grid.frame.origin_y, 0};
  s_.info.origin.orientation = {0, 0, std::sin(grid.frame.origin_yaw / 2),
                                std::cos(grid.frame.origin_yaw / 2)};
  s_.data._maximum = s_.data._length = static_cast<uint32_t>(grid.cells.size());
  s_.data._buffer = const_cast<int8_t*>(grid.cells.data());
  s_.data._release = false;
}

bool FromWire(const nav_msgs_msg_dds__OccupancyGrid_& s, const Limits& limits, OccupancyGrid* out,
              RosTime* stamp, std::string* why) {
  Checker c{why};
  c(GoodString(s.header.frame_id, limits.max_string, false), "header.frame_id too long");
  const uint64_t n = uint64_t{s.info.width} * s.info.height;
  c(s.info.width > 0 && s.info.height > 0,
    "grid of " + std::to_string(s.info.width) + "x" + std::to_string(s.info.height) + " cells");
  c(n <= limits.max_pixels, "grid of " + std::to_string(n) + " cells exceeds the limit " +
                                std::to_string(limits.max_pixels));
  c(s.data._length == n, "grid data holds " + std::to_string(s.data._length) +
                             " cells, width*height = " + std::to_string(n));
  c(std::isfinite(s.info.resolution) && s.info.resolution > 0,
    "grid resolution is not a positive number");
  const auto& p = s.info.origin.position;
  const auto& q = s.info.origin.orientation;
  c(Finite(p.x) && Finite(p.y) && Finite(p.z) && Finite(q.x) && Finite(q.y) && Finite(q.z) &&
        Finite(q.w) && std::fabs(p.x) < 1e7 && std::fabs(p.y) < 1e7,
    "grid origin not finite or beyond 10000 km");
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  // A map is planar: its orientation is a turn about z (x and y components ~0).
  c(norm > 0.5 && norm < 1.5 && std::fabs(q.x) <= 1e-3 * norm && std::fabs(q.y) <= 1e-3 * norm,
    "grid origin orientation is not a unit turn about z");
  if (!c.ok) return false;
  for (uint32_t i = 0; i < s.data._length; ++i) {
    const int v = s.data._buffer[i];
    if (!c(v >= -1 && v <= 100,
           "cell " + std::to_string(i) + " holds " + std::to_string(v) + ", outside -1..100")) {
      return false;
    }
  }
  OccupancyGrid g;
  g.width = s.info.width;
  g.height = s.info.height;
  g.frame.resolution = s.info.resolution;
  g.frame.origin_x = p.x;
  g.frame.origin_y = p.y;
  g.frame.origin_yaw = 2 * std::atan2(q.z, q.w);
  g.frame.frame_id = S(s.header.frame_id);
  g.cells.assign(s.data._buffer, s.data._buffer + n);
  *out = std::move(g);
  *stamp = {s.header.stamp.sec, s.header.stamp.nanosec};
  return true;
}

// ---- robot maps
RobotMapOut::RobotMapOut(const std::string& robot, const MapImage& image,
                         const std::optional<MapFrame>& frame, RosTime stamp)
    : robot_(robot), frame_id_(frame ? frame->frame_id : "") {
  s_.robot = Str(robot_);
  s_.version = ContentVersion(image);
  s_.stamp_sec = stamp.sec;
  s_.stamp_nanosec = stamp.nanosec;
  s_.frame_id = Str(frame_id_);
  if (frame) {
    s_.resolution = frame->resolution;
    s_.origin_x = frame->origin_x;
    s_.origin_y = frame->origin_y;
    s_.origin_yaw = frame->origin_yaw;
  }
  s_.width = image.width;
  s_.height = image.height;
  s_.encoding = kZlibPixels;
  encoded_ = Deflate(image.pixels);
  Borrow(&s_.pixels, encoded_);
}

bool FromWire(const mapalign_wire_RobotMapSample& s, const Limits& limits, RobotMapIn* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.robot, 256, true) && s.robot[0] != '@', "robot id empty, too long or reserved");
  const std::string id = S(s.robot).substr(0, 64);
  c(GoodString(s.frame_id, limits.max_string, false), "robot '" + id + "': frame_id too long");
  c(s.width > 0 && s.height > 0, "robot '" + id + "': size " + std::to_string(s.width) + "x" +
                                     std::to_string(s.height) + " is not positive");
  c(Finite(s.resolution) && s.resolution >= 0 && Finite(s.origin_x) && Finite(s.origin_y) &&
        Finite(s.origin_yaw) && std::fabs(s.origin_x) < 1e7 && std::fabs(s.origin_y) < 1e7,
    "robot '" + id + "': resolution/origin not finite, negative or beyond 10000 km");
  if (!c.ok) return false;
  const uint64_t n = static_cast<uint64_t>(s.width) * static_cast<uint64_t>(s.height);
  if (!c(n <= limits.max_pixels, "robot '" + id + "': " + std::to_string(n) +
                                     " pixels exceed the limit " +
                                     std::to_string(limits.max_pixels))) {
    return false;
  }
  RobotMapIn m;
  m.robot = S(s.robot);
  m.stamp = {s.stamp_sec, s.stamp_nanosec};
  m.image.width = s.width;
  m.image.height = s.height;
  std::string problem;
  if (!c(Decode(s.encoding, s.pixels._buffer, s.pixels._length, n, &m.image.pixels, &problem),
         "robot '" + id + "': " + problem) ||
      !c(ContentVersion(m.image) == s.version,
         "robot '" + id + "': version is not the content's hash")) {
    return false;
  }
  m.version = s.version;
  if (s.resolution > 0) {
    MapFrame f;
    f.resolution = s.resolution;
    f.origin_x = s.origin_x;
    f.origin_y = s.origin_y;
    f.origin_yaw = s.origin_yaw;
    f.frame_id = s.frame_id && s.frame_id[0] ? S(s.frame_id) : m.robot + "/map";
    m.frame = f;
  }
  *out = std::move(m);
  return true;
}

// ---- placements
PlacementOut::PlacementOut(const PlacementRecord& p) : p_(p) {
  s_.robot = Str(p_.robot);
  s_.version = p_.version;
  s_.stamp_sec = p_.stamp.sec;
  s_.stamp_nanosec = p_.stamp.nanosec;
  s_.status = Str(p_.status);
  s_.stale = p_.stale;
  s_.frame = Str(p_.frame);
  s_.frame_id = Str(p_.frame_id);
  std::copy(p_.matrix.m.begin(), p_.matrix.m.end(), s_.matrix);
  s_.has_metric = p_.metric.has_value();
  if (p_.metric) std::copy(p_.metric->m.begin(), p_.metric->m.end(), s_.metric);
  s_.score = p_.score;
  s_.reason = Str(p_.reason);
  s_.confidence = p_.confidence;
}

bool FromWire(const mapalign_wire_PlacementSample& s, const Limits& limits, PlacementRecord* out,
              std::string* why) {
  Checker c{why};
  c(GoodString(s.robot, 256, true), "placement: robot id empty or too long");
  const std::string id = S(s.robot).substr(0, 64);
  for (const char* text : {s.status, s.frame, s.frame_id, s.reason}) {
    c(GoodString(text, limits.max_string, false), "placement of '" + id + "': text too long");
  }
  const std::string status = S(s.status);
  c(status == "ok" || status == "pending" || status == "no_alignment" || status == "unconnected",
    "placement of '" + id + "': unknown status '" + status.substr(0, 32) + "'");
  bool finite = Finite(s.score);
  for (int i = 0; i < 6; ++i) finite = finite && Finite(s.matrix[i]) && Finite(s.metric[i]);
  c(finite, "placement of '" + id + "': numbers not finite");
  c(s.confidence >= 0 && s.confidence <= 1, "placement of '" + id + "': confidence not in [0, 1]");
  if (!c.ok) return false;
  PlacementRecord p;
  p.robot = S(s.robot);
  p.version = s.version;
  p.stamp = {s.stamp_sec, s.stamp_nanosec};
  p.status = status;
  p.stale = s.stale;
  p.frame = S(s.frame);
  p.frame_id = S(s.frame_id);
  std::copy(s.matrix, s.matrix + 6, p.matrix.m.begin());
  if (s.has_metric) {
    Transform t;
    std::copy(s.metric, s.metric + 6, t.m.begin());
    p.metric = t;
  }
  p.score = s.score;
  p.reason = S(s.reason);
  p.confidence = s.confidence;
  *out = std::move(p);
  return true;
}

}  // namespace mapalign::wire
