// Hand-built arrangements for the hypothesizer and scorer tests and benchmarks: faces with
// correct polygons, areas, OMBBs, centers and weights, without running the interpreter.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::testing {

// A face from a simple polygon with positive shoelace area. The OMBB is the axis-aligned
// bounding box (the minimal one for the axis-aligned rectilinear faces built here), corners in
// the polygon's orientation starting at the top-left; the center is the vertex mean.
inline Face PolygonFace(const Polygon& polygon) {
  Face f;
  f.polygon = polygon;
  f.area = SignedArea(polygon);
  double x0 = polygon[0].x, y0 = polygon[0].y, x1 = x0, y1 = y0;
  for (const Point& p : polygon) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  f.ombb = {Point{x0, y0}, Point{x1, y0}, Point{x1, y1}, Point{x0, y1}};
  f.center = VertexMean(polygon);
  return f;
}

// Axis-aligned rectangle [x0, x1] x [y0, y1].
inline Face RectFace(double x0, double y0, double x1, double y1) {
  return PolygonFace({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// An L-shaped room: the rectangle [x0, x1] x [y0, y1] without its corner
// [cx, x1] x [cy, y1] (x0 < cx < x1, y0 < cy < y1).
inline Face LFace(double x0, double y0, double x1, double y1, double cx, double cy) {
  return PolygonFace({{x0, y0}, {x1, y0}, {x1, cy}, {cx, cy}, {cx, y1}, {x0, y1}});
}

// Fills area weights (area / total area) and the image size.
inline Arrangement MakeArrangement(int width, int height, std::vector<Face> faces) {
  Arrangement a;
  a.image_width = width;
  a.image_height = height;
  double total = 0;
  for (const Face& f : faces) total += f.area;
  for (Face& f : faces) f.area_weight = total > 0 ? f.area / total : 0;
  a.faces = std::move(faces);
  return a;
}

// The same arrangement seen through t (polygons, OMBBs and centers mapped; areas recomputed;
// weights unchanged since they are relative). t must preserve orientation.
inline Arrangement TransformArrangement(const Arrangement& a, const Transform& t, int width,
                                        int height) {
  Arrangement out = a;
  out.image_width = width;
  out.image_height = height;
  for (Face& f : out.faces) {
    f.polygon = TransformPolygon(f.polygon, t);
    f.area = SignedArea(f.polygon);
    for (Polygon& hole : f.holes) {
      hole = TransformPolygon(hole, t);
      f.area -= SignedArea(hole);
    }
    for (Point& p : f.ombb) p = t.Apply(p);
    f.center = t.Apply(f.center);
  }
  return out;
}

// An office-like arrangement of about `rooms` faces: rows of rooms of varied widths on both
// sides of horizontal corridors, every fifth room L-shaped, each corridor one long face.
// Deterministic (no randomness), roughly 30 x 30 px per room.
inline Arrangement OfficeArrangement(int rooms) {
  std::vector<Face> faces;
  const double depth = 40, corridor = 12, row_length = 600;
  int made = 0;
  double y = 10;
  while (made < rooms) {
    for (int side = 0; side < 2 && made < rooms; ++side) {
      const double y0 = y, y1 = y + depth;
      double x = 10;
      int k = 0;
      while (x < row_length && made < rooms) {
        const double w = 24 + 9 * ((made * 7 + k * 3) % 5);
        if (made % 5 == 4) {
          faces.push_back(LFace(x, y0, x + w, y1, x + w * 0.6, y0 + depth * 0.5));
        } else {
          faces.push_back(RectFace(x, y0, x + w, y1));
        }
        x += w;
        ++made;
        ++k;
      }
      y = y1;
      if (side == 0 && made < rooms) {
        faces.push_back(RectFace(10, y, x, y + corridor));
        y += corridor;
      }
    }
    y += 6;
  }
  double max_x = 0, max_y = 0;
  for (const Face& f : faces) {
    for (const Point& p : f.polygon) {
      max_x = std::max(max_x, p.x);
      max_y = std::max(max_y, p.y);
    }
  }
  return MakeArrangement(static_cast<int>(max_x) + 10, static_cast<int>(max_y) + 10,
                         std::move(faces));
}

}  // namespace mapalign::testing
