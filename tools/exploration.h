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

// What a robot that kept to the corridors would have seen: free space wider than a door
// (`door_px`: a room behind a door narrower than that is a place of its own) splits into
// places; the corridor is the most elongated of the large ones (area against its widest
// clearance: a corridor is long for its width, a room is not); the map keeps that place grown
// back to its walls and what is seen a few pixels beyond (the walls along it, door jambs), the
// rest unknown. Empty pixels when no place is found.
MapImage CorridorsOnly(const MapImage& map, int door_px);

}  // namespace mapalign::cli
