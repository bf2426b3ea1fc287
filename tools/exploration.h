// A map as a robot exploring it would have seen it so far: a breadth-first walk through free
// space from one spot, for `mapalign replay --grow` and the grown evaluation sets of
// bench/make_grown.
#pragma once
#include <vector>

#include "mapalign/core.h"

namespace mapalign::cli {

// Steps of the walk from the free pixel nearest the free pixels' centroid to every known pixel
// (walls are reached but not walked through); -1 for unknown or unreachable pixels.
std::vector<int> ExplorationOrder(const MapImage& map);

// The part of `map` seen after `fraction` of the walk of `order`; the rest unknown.
MapImage Revealed(const MapImage& map, const std::vector<int>& order, double fraction);

}  // namespace mapalign::cli
