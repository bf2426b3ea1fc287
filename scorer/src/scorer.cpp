#include "mapalign/scorer.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <string>
#include <thread>

#include "clip.h"

namespace mapalign {
namespace {

struct SourceFace {
  Polygon polygon;             // simplified, positive area
  std::vector<Polygon> holes;  // simplified, positive area
  double area = 0;             // of the polygon minus its holes
  double weight = 0;
  Point center;
};

struct DestinationFace {
  Polygon polygon;
  std::vector<Polygon> holes;
  clip::Box box;
  double area = 0;  // of the polygon minus its holes
  double weight = 0;
  Point center;
  std::vector<clip::ConvexPiece> pieces;
  std::vector<clip::ConvexPiece> hole_pieces;  // of all holes (they are disjoint)
};

// Buffers reused across hypotheses by one thread.
struct Scratch {
  Polygon transformed;
  std::vector<Polygon> transformed_holes;
  std::vector<clip::Box> hole_boxes;
  Polygon clip_a;
  Polygon clip_b;
};

void CheckFace(const Face& f, const char* which, size_t index) {
  auto fail = [&](const std::string& problem) {
    throw Error(Error::Kind::kInput, std::string("scorer: ") + which + " face " +
                                         std::to_string(index) + ": " + problem);
  };
  for (const Point& p : f.polygon) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail("non-finite polygon vertex");
  }
  for (const Polygon& hole : f.holes) {
    for (const Point& p : hole) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail("non-finite hole vertex");
    }
  }
  if (!std::isfinite(f.center.x) || !std::isfinite(f.center.y)) fail("non-finite center");
  if (!std::isfinite(f.area_weight) || f.area_weight < 0) {
    fail("area_weight must be finite and >= 0, got " + std::to_string(f.area_weight));
  }
}

bool InHole(const std::vector<Polygon>& holes, Point p) {
  for (const Polygon& hole : holes) {
    if (Contains(hole, p)) return true;
  }
  return false;
}

// The face's polygon simplified and its holes those of positive area; its area net of them.
void SimplifyFace(const Face& f, Polygon* polygon, std::vector<Polygon>* holes, double* area) {
  *polygon = clip::Simplify(f.polygon);
  *area = polygon->size() >= 3 ? SignedArea(*polygon) : 0;
  for (const Polygon& h : f.holes) {
    Polygon hole = clip::Simplify(h);
    if (hole.size() < 3) continue;
    *area -= SignedArea(hole);
    holes->push_back(std::move(hole));
  }
}

}  // namespace

struct ScoringContext::Impl {
  std::vector<SourceFace> src;
  std::vector<DestinationFace> dst;

  // Uniform grid over the destination bounding boxes: cell -> faces whose box overlaps it,
  // ascending (CSR layout).
  double gx0 = 0, gy0 = 0, cell_w = 1, cell_h = 1;
  int gw = 0, gh = 0;
  std::vector<uint32_t> cell_start;
  std::vector<uint32_t> cell_faces;

  void BuildGrid();
  double Score(const Transform& t, Scratch* scratch) const;
  // Area of T(s) intersected with d; scratch holds T(s) and its holes.
  static double Intersection(const clip::Box& tbox, const DestinationFace& d, Scratch* scratch);
};

// Holes taken out by inclusion-exclusion: each face's holes lie inside its polygon and apart
// from each other.
double ScoringContext::Impl::Intersection(const clip::Box& tbox, const DestinationFace& d,
                                          Scratch* scratch) {
  auto area = [&](const Polygon& subject, const clip::Box& box,
                  const std::vector<clip::ConvexPiece>& pieces) {
    return clip::IntersectionArea(subject, box, pieces, &scratch->clip_a, &scratch->clip_b);
  };
  double inter = area(scratch->transformed, tbox, d.pieces);
  inter -= area(scratch->transformed, tbox, d.hole_pieces);
  for (size_t h = 0; h < scratch->transformed_holes.size(); ++h) {
    const Polygon& hole = scratch->transformed_holes[h];
    const clip::Box& hbox = scratch->hole_boxes[h];
    inter -= area(hole, hbox, d.pieces);
    inter += area(hole, hbox, d.hole_pieces);
  }
  return std::max(0.0, inter);
}

void ScoringContext::Impl::BuildGrid() {
  clip::Box all{HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const auto& d : dst) {
    if (d.polygon.empty()) continue;
    all.x0 = std::min(all.x0, d.box.x0);
    all.y0 = std::min(all.y0, d.box.y0);
    all.x1 = std::max(all.x1, d.box.x1);
    all.y1 = std::max(all.y1, d.box.y1);
  }
  const int side = std::clamp(static_cast<int>(std::ceil(2 * std::sqrt(dst.size()))), 1, 256);
  if (!(all.x0 <= all.x1)) return;  // no usable destination face: gw = gh = 0
  gw = gh = side;
  gx0 = all.x0;
  gy0 = all.y0;
  cell_w = std::max((all.x1 - all.x0) / gw, 1e-9);
  cell_h = std::max((all.y1 - all.y0) / gh, 1e-9);
  std::vector<std::vector<uint32_t>> cells(static_cast<size_t>(gw) * gh);
  for (size_t j = 0; j < dst.size(); ++j) {
    if (dst[j].polygon.empty()) continue;
    const clip::Box& b = dst[j].box;
    const int cx0 = std::clamp(static_cast<int>((b.x0 - gx0) / cell_w), 0, gw - 1);
    const int cx1 = std::clamp(static_cast<int>((b.x1 - gx0) / cell_w), 0, gw - 1);
    const int cy0 = std::clamp(static_cast<int>((b.y0 - gy0) / cell_h), 0, gh - 1);
    const int cy1 = std::clamp(static_cast<int>((b.y1 - gy0) / cell_h), 0, gh - 1);
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) cells[static_cast<size_t>(cy) * gw + cx].push_back(j);
    }
  }
  cell_start.assign(cells.size() + 1, 0);
  for (size_t c = 0; c < cells.size(); ++c) {
    cell_start[c + 1] = cell_start[c] + static_cast<uint32_t>(cells[c].size());
    cell_faces.insert(cell_faces.end(), cells[c].begin(), cells[c].end());
  }
}

double ScoringContext::Impl::Score(const Transform& t, Scratch* scratch) const {
  for (double v : t.m) {
    if (!std::isfinite(v)) return 0;
  }
  const double det = t.m[0] * t.m[4] - t.m[1] * t.m[3];
  if (!(std::abs(det) > 1e-12) || gw == 0) return 0;
  const double abs_det = std::abs(det);
  const double shape_norm = std::expm1(1.0);
  double score = 0;
  for (const SourceFace& s : src) {
    const Point tc = t.Apply(s.center);
    // A point outside the grid's extent lies outside every destination box.
    const double fx = (tc.x - gx0) / cell_w, fy = (tc.y - gy0) / cell_h;
    if (!(fx >= 0 && fy >= 0 && fx <= gw && fy <= gh)) continue;
    const int cx = std::min(static_cast<int>(fx), gw - 1),
              cy = std::min(static_cast<int>(fy), gh - 1);
    const size_t cell = static_cast<size_t>(cy) * gw + cx;
    const double area_t = abs_det * s.area;  // area of T(f_i)
    bool transformed = false;
    clip::Box tbox{};
    int best = -1;
    double best_diff = 0;
    for (uint32_t k = cell_start[cell]; k < cell_start[cell + 1]; ++k) {
      const uint32_t j = cell_faces[k];
      const DestinationFace& d = dst[j];
      if (!d.box.Contains(tc) || !Contains(d.polygon, tc) || InHole(d.holes, tc)) continue;
      if (!transformed) {
        scratch->transformed.resize(s.polygon.size());
        for (size_t v = 0; v < s.polygon.size(); ++v)
          scratch->transformed[v] = t.Apply(s.polygon[v]);
        tbox = clip::BoundingBox(scratch->transformed);
        scratch->transformed_holes.resize(s.holes.size());
        scratch->hole_boxes.resize(s.holes.size());
        for (size_t h = 0; h < s.holes.size(); ++h) {
          scratch->transformed_holes[h] = TransformPolygon(s.holes[h], t);
          scratch->hole_boxes[h] = clip::BoundingBox(scratch->transformed_holes[h]);
        }
        transformed = true;
      }
      if (!tbox.Contains(d.center) || !Contains(scratch->transformed, d.center)) continue;
      if (InHole(scratch->transformed_holes, d.center)) continue;
      const double diff = std::abs(area_t - d.area);
      if (best < 0 || diff < best_diff) {
        best = static_cast<int>(j);
        best_diff = diff;
      }
    }
    if (best < 0) continue;
    const DestinationFace& d = dst[best];
    const double inter = std::min(Intersection(tbox, d, scratch), std::min(area_t, d.area));
    const double uni = area_t + d.area - inter;
    const double iou = uni > 0 ? inter / uni : 0;
    score += std::min(s.weight, d.weight) * (std::expm1(iou) / shape_norm);
  }
  return score;
}

ScoringContext::ScoringContext(const Arrangement& src, const Arrangement& dst) : impl_(new Impl) {
  try {
    for (size_t i = 0; i < src.faces.size(); ++i) {
      const Face& f = src.faces[i];
      CheckFace(f, "source", i);
      SourceFace s;
      SimplifyFace(f, &s.polygon, &s.holes, &s.area);
      s.weight = f.area_weight;
      s.center = f.center;
      // A degenerate face can match nothing; keep the index order of the others.
      if (s.area > 0) impl_->src.push_back(std::move(s));
    }
    for (size_t j = 0; j < dst.faces.size(); ++j) {
      const Face& f = dst.faces[j];
      CheckFace(f, "destination", j);
      DestinationFace d;
      SimplifyFace(f, &d.polygon, &d.holes, &d.area);
      if (!(d.area > 0)) {
        // Keep the slot (indices are face ids for tie-breaking) but make it unreachable.
        d.polygon.clear();
        d.holes.clear();
        d.box = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
      } else {
        d.box = clip::BoundingBox(d.polygon);
        d.pieces = clip::ConvexDecompose(d.polygon);
        for (const Polygon& hole : d.holes) {
          const std::vector<clip::ConvexPiece> pieces = clip::ConvexDecompose(hole);
          d.hole_pieces.insert(d.hole_pieces.end(), pieces.begin(), pieces.end());
        }
      }
      d.weight = f.area_weight;
      d.center = f.center;
      impl_->dst.push_back(std::move(d));
    }
    impl_->BuildGrid();
  } catch (...) {
    delete impl_;
    throw;
  }
}

ScoringContext::~ScoringContext() { delete impl_; }

double ScoringContext::MatchScore(const Transform& transform) const {
  Scratch scratch;
  return impl_->Score(transform, &scratch);
}

std::vector<MatchScore> ScoreAll(const ScoringContext& context,
                                 const std::vector<Hypothesis>& hypotheses, unsigned threads) {
  std::vector<MatchScore> out(hypotheses.size());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const size_t n = hypotheses.size();
  const size_t workers = std::min<size_t>(threads, n);
  auto run = [&](size_t begin, size_t end) {
    Scratch scratch;
    for (size_t k = begin; k < end; ++k) {
      out[k].hypothesis_id = hypotheses[k].id;
      out[k].score = context.impl_->Score(hypotheses[k].transform, &scratch);
    }
  };
  if (workers <= 1) {
    run(0, n);
    return out;
  }
  // Contiguous chunks; each result depends only on its hypothesis, so the split is invisible.
  // An exception escaping a std::thread terminates the process: each worker keeps its own and
  // the first is rethrown here, after every worker has joined.
  std::vector<std::exception_ptr> errors(workers);
  auto guarded = [&](size_t w) {
    try {
      run(n * w / workers, n * (w + 1) / workers);
    } catch (...) {
      errors[w] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(guarded, w);
  guarded(0);
  for (auto& th : pool) th.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

}  // namespace mapalign
