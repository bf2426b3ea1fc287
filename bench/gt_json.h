// JSON pieces of the ground-truth files the bench generators write (the gt.json that
// `mapalign eval` reads): numbers exact (%.17g), strings quoted, point lists.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::bench {

inline std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

inline std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

inline std::string Points(const std::vector<Point>& points) {
  std::string out = "[";
  for (size_t i = 0; i < points.size(); ++i) {
    out += (i ? ", [" : "[") + Number(points[i].x) + ", " + Number(points[i].y) + "]";
  }
  return out + "]";
}

}  // namespace mapalign::bench
