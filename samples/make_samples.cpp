// Writes the demo pair of samples/ (the PNGs are committed; rerun only to change them):
//   office_layout.png  an office-like floor plan (tests/support/floor_plan.h), the destination;
//   office_scan.png    a rotated, scaled, shifted, noisy copy of part of it, the source;
//   truth.json         the source -> destination matrix that produced them (gt.json convention).
//
// usage: mapalign_make_samples OUTPUT_DIR
#include <cstdio>
#include <fstream>
#include <string>

#include "floor_plan.h"

namespace {

using mapalign::Transform;
namespace mt = mapalign::testing;

// The scan: 17 deg clockwise, 0.8 x, shifted; the lower right rooms are cropped away and a few
// pixels are flipped, as a robot's partial map would be.
mt::Distortion ScanDistortion() {
  mt::Distortion d;
  d.similarity = {0.8, 17.0, 150.0, -20.0};
  d.width = 700;
  d.height = 560;
  d.noise_fraction = 0.002;
  d.keep = {0, 0, 470, 480};
  d.seed = 7;
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const mapalign::MapImage layout = mt::Draw(mt::OfficePlan());
  const mt::Distortion d = ScanDistortion();
  const mapalign::MapImage scan = mt::Distort(layout, d);
  mt::WritePng(layout, dir + "/office_layout.png");
  mt::WritePng(scan, dir + "/office_scan.png");

  // Distort maps layout -> scan; the alignment to find is scan -> layout, its inverse.
  Transform truth;
  mapalign::Invert(mapalign::FromSimilarity(d.similarity), &truth);
  const auto& m = truth.m;
  std::ofstream out(dir + "/truth.json");
  char text[512];
  std::snprintf(text, sizeof(text),
                "{\"src\": \"office_scan.png\", \"dst\": \"office_layout.png\",\n"
                " \"matrix\": [[%.9f, %.9f, %.6f], [%.9f, %.9f, %.6f], [0, 0, 1]]}\n",
                m[0], m[1], m[2], m[3], m[4], m[5]);
  out << text;
  if (!out) {
    std::fprintf(stderr, "cannot write %s/truth.json\n", dir.c_str());
    return 1;
  }
  std::printf("wrote %s/office_layout.png, office_scan.png, truth.json\n", dir.c_str());
  return 0;
}
