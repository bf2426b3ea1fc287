// Generated alignment pairs with exact ground truth, for conditions the dev buildings do not
// cover: a clean floor plan as the destination, and as the source the same building furnished
// (tables, shelves, blobs touching walls), cropped to a part of it, turned by any angle, scaled
// 0.7-1.4, with sensor-like noise and unknown space. Plans are procedural (random room
// subdivisions, rows of identical rooms, a wing at a second unrelated angle, a curved wing, a
// hall around a core) or any given
// layout image (e.g. a dev building's). bench/make_pairs writes them as a gt.json set that
// `mapalign eval` measures; tests use a few.
#pragma once

#include <string>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::testing {

enum class PlanStyle {
  kRooms,       // random subdivision of a rectangular building into rooms, doors in every wall
  kIdentical,   // corridors lined with rows of equal rooms
  kTwoAngles,   // a Manhattan block and a wing at an unrelated angle (20-70 deg) joined to it
  kRingHall,    // a wide hall all the way around a core of rooms (the core: an island in it)
  kCurvedWing,  // a Manhattan block and a wing of rooms along an arc, around a courtyard
};

const char* PlanStyleName(PlanStyle style);

// A clean floor plan: walls 0, rooms 255, outside 127. With `symbols`, as an architect's
// drawing has them: doors' leaves and swing arcs, windows, room labels (the same building).
MapImage GeneratePlan(PlanStyle style, unsigned seed, bool symbols = false);

struct GeneratedPair {
  MapImage src;     // furnished, cropped, warped, noisy
  MapImage dst;     // the clean plan
  Transform truth;  // src px -> dst px
  // Points of the building inside the source's view, in both maps (the keypoints gt.json
  // carries for the strict criterion).
  std::vector<Point> src_keypoints, dst_keypoints;
  double kept_fraction = 0;  // of the plan's building area left in the source
  // How well the crop's walls fit the plan at the best placement other than the truth (1: as
  // well as at the truth, so no one could place it). See PairRecipe::identifiable_only.
  double other_agreement = 0;
  // RMS distance of the truth's image of the source keypoints from the destination keypoints:
  // 0 unless the source is bent (PairRecipe::bend_deg), when no similarity maps all of it.
  double rms_residual = 0;
};

struct PairRecipe {
  unsigned seed = 1;
  double min_kept = 0.25;  // fraction of the building the source keeps, drawn in [min, max]
  double max_kept = 0.9;
  double min_scale = 0.7;
  double max_scale = 1.4;
  double furniture = 1.0;  // pieces of furniture per room, on average x this
  double noise_fraction = 0.002;
  // Crops whose walls fit another placement in the clean plan (a quarter turn or a shift away)
  // about as well as their own are drawn again: a corridor of equal rooms with no end of the
  // building in view can be placed by no one, so it measures luck, not the method.
  bool identifiable_only = true;
  double max_other_agreement = 0.95;  // i.e. at least 5 % of its walls fit only the truth
  // Both maps drawn on white, as plans exported from a drawing program are: no unknown space
  // around the building or around the crop, so nothing but walls says where the building ends.
  bool white_surround = false;
  // The source's unknown space (around the building and beyond the crop) black, as a crop
  // turned with a black fill; the plan keeps its own.
  bool black_surround = false;
  // Both maps blurred by a Gaussian of this sigma (px; 0: none), as plans exported with
  // anti-aliasing or scanned, and maps saved smoothed: wall edges ramp through every gray.
  double blur_px = 0;
  // The plan's walls drawn as outlines, as CAD plans draw them: a wall is its two 1 px edges
  // with white between them. The source (a robot's map) keeps them solid.
  bool hollow_walls = false;
  // The source bent as a SLAM map drifts: its heading turns steadily along one axis (in a
  // direction of its own) by up to this much across its extent (degrees; drawn in [half, all],
  // either way round), so that no similarity fits all of it. The truth is then the
  // least-squares similarity of the keypoints, as the Halmstad set's is, and rms_residual what
  // it leaves.
  double bend_deg = 0;
};

// The source is made from `plan` by the recipe; the destination is `plan` itself.
GeneratedPair MakePair(const MapImage& plan, const PairRecipe& recipe);

}  // namespace mapalign::testing
