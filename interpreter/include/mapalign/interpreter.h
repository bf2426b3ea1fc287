// Interpretation: an occupancy map -> the pruned arrangement of its wall lines (regions).
#pragma once

#include <optional>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// How a pair of maps is read: every pixel made `up` x `up` (rooms shown in few pixels), or every
// `down` x `down` block pooled into one pixel (rooms shown in many); never both. On top of
// `down`, one map can be pooled further (`src_pool`, `dst_pool`) when it shows rooms far larger
// in pixels than the other; never with `up`.
struct ReadingScale {
  uint32_t up = 1;
  uint32_t down = 1;
  uint32_t src_pool = 1;
  uint32_t dst_pool = 1;
  bool operator==(const ReadingScale& o) const {
    return up == o.up && down == o.down && src_pool == o.src_pool && dst_pool == o.dst_pool;
  }
  bool operator!=(const ReadingScale& o) const { return !(*this == o); }
  bool AsIs() const { return up == 1 && down == 1 && src_pool == 1 && dst_pool == 1; }
};

// The reading scale set in the options (interpreter.upsampling, downsampling, source_pooling,
// destination_pooling; 0 reads as 1).
ReadingScale ReadingScaleOf(const proto::InterpreterOptions& options);

// The whole interpretation of method-notes.md section 1 (map files are read by the formats
// library: mapalign/formats.h). A drawing's `drawn_walls` give the lines directly. Only open faces
// (occupancy below max_face_occupancy) are kept, and area weights are fractions of their total
// area. A map with no detectable walls yields an arrangement with no faces (never an exception).
// The map is read at upsampling / downsampling (a map of a pair: MapReadingOptions), and the
// arrangement is in the pixels read (InMapPixels brings a transform between two such back).
Arrangement Interpret(const MapImage& map, const proto::InterpreterOptions& options);

// The scale a pair of maps is read at: interpreter.upsampling, downsampling, source_pooling,
// destination_pooling where set, else chosen from the two maps' details as read as they are.
ReadingScale PairReading(const MapDetail& src, const MapDetail& dst,
                         const proto::InterpreterOptions& options);

// The options a pair read at `scale` is aligned with: that reading scale, and when upsampled k
// times the wall agreement radius and the structure's (refinement.agreement_px, structure_px)
// k times as wide, so that walls that agree in the maps' own pixels still do (a bent map's
// walls fit no similarity closely) and the confidence reads the walls as it was fitted to. A
// pooled reading keeps them: its pixels are as coarse as those they were chosen for. With one
// map pooled further, the scale window (hypothesizer.min_scale, max_scale, of the maps' own
// pixels) becomes the window of the pixels read.
proto::AlignOptions ReadingOptions(const proto::AlignOptions& options, ReadingScale scale);

// The scale window of a pair whose median open spaces lie more than
// hypothesizer.open_space_scale_ratio apart: [min_scale, max_scale] widened to take in
// [r / 2, 2 r], r = destination's / source's. Otherwise the options as they are.
proto::AlignOptions WindowAboutOpenSpace(const proto::AlignOptions& options, const MapDetail& src,
                                         const MapDetail& dst);

// The options a pair of maps with these details (as read as they are) is aligned with: read at
// PairReading's scale (ReadingOptions), in the window about their open spaces
// (WindowAboutOpenSpace).
proto::AlignOptions PairOptions(const proto::AlignOptions& options, const MapDetail& src,
                                const MapDetail& dst);

// A map's detail as read as it is, whatever the reading scale in the options (without the rest
// of the reading): what a pair's reading is chosen from before either map is read. A map whose
// known window holds more than kDetailPreviewPixels is measured on a preview pooled to about
// that size, its median scaled back (within 1 % on the Halmstad maps x3): a 40 MP plan's detail
// took 2 s in full, longer than reading it pooled, for a figure that only chooses how to read
// it. Maps up to that size are measured in full, so that a reading chosen at a threshold of the
// median (d = floor(m / 20)) is not moved by the preview's error.
inline constexpr double kDetailPreviewPixels = 1 << 24;
MapDetail DetailOf(const MapImage& map, const proto::InterpreterOptions& options);

// A map's first look, before its pair's reading is known: its detail, and its arrangement read
// as given (`as_given`: the map's MapReadingOptions) when that is the cheaper way to the detail.
// A map of more than 2^22 pixels, which its pair may pool and then never reads whole, or one
// not read as it is, has its detail taken alone (DetailOf); a smaller one is read at once, since
// most pairs read it as it is and its detail alone costs about half its reading.
struct FirstLook {
  MapDetail detail;
  std::optional<Arrangement> arrangement;
};
FirstLook LookAt(const MapImage& map, const proto::InterpreterOptions& as_given);

// A transform between two maps read at `scale`, in the maps' own pixels; and back.
Transform InMapPixels(const Transform& read, ReadingScale scale);
Transform InReadPixels(const Transform& in_map, ReadingScale scale);

}  // namespace mapalign
