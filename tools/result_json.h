// JSON text of results, shared by the CLI and the distributed pipeline so that both print the
// same thing. Doubles are printed with %.17g (round-trip exact): two runs can be compared
// bit for bit on their text.
#pragma once

#include <optional>
#include <string>

#include "mapalign.pb.h"
#include "mapalign/core.h"
#include "mapalign/formats.h"

namespace mapalign::cli {

// A JSON number (%.17g; non-finite values become null), and a quoted, escaped JSON string.
std::string JsonNumber(double value);
std::string JsonString(const std::string& text);

// The 3x3 matrix [[a,b,tx],[c,d,ty],[0,0,1]] (source px -> destination px, gt.json's convention).
std::string MatrixJson(const Transform& transform);

// The two maps a result answers, as results name them: their paths, and their metric frames
// (with the raster heights the pixel <-> metric conversion needs) when they have them.
struct ResultMaps {
  std::string src, dst;
  std::optional<MapFrame> src_frame, dst_frame;
  int src_height = 0, dst_height = 0;
  // The metric transform, when both frames are known and the result is aligned.
  std::optional<MetricTransform> Metric(const AlignmentResult& result) const;
};

// The frame names of --frames: "SRC_FRAME,DST_FRAME", or empty ones for the maps' own (e.g.
// "map"). Throws Error(kUsage) when `flag` is neither empty nor two non-empty names.
struct FrameNames {
  std::string src, dst;
};
FrameNames ParseFrames(const std::string& flag);

// From loaded maps, their frames renamed by `names` where those are given.
ResultMaps MapsOf(const LoadedMap& src, const LoadedMap& dst, const FrameNames& names);

// The object `mapalign align` prints, on one line:
// {"status":"ok"|"no_alignment","reason":...,"src":...,"dst":...,"matrix":[[...],[...],[0,0,1]]
//  (null when not aligned),"similarity":{"scale","rotation_deg","tx","ty"} (null when not
//  aligned),"metric":{"src_frame","dst_frame","matrix","x","y","yaw","scale"} (only when both
//  maps have a metric frame; null when not aligned),"score","hypothesis_id",
//  "hypotheses":{"generated","kept","scored"},"faces":{"src","dst"},"times_ms":{"interpret_src",
//  "interpret_dst","hypothesize","score","select","total"}}
std::string AlignmentJson(const AlignmentResult& result, const ResultMaps& maps);

// The same result as the protobuf record (idl/mapalign.proto, AlignmentRecord), and its text in
// the protobuf JSON mapping (field names as in the .proto, every field printed): the form for
// programs that read results with protobuf. The matrices are 9 numbers, row-major.
proto::AlignmentRecord AlignmentRecordOf(const AlignmentResult& result, const ResultMaps& maps);
std::string AlignmentRecordJson(const AlignmentResult& result, const ResultMaps& maps);

// The arrangement `mapalign interpret` prints: image size, orientations, lines, walls, faces
// (polygon, area, occupancy, center, ombb, weight, neighbors, open_sides: the indices of the
// ombb sides that end where the explored map does), and the wall point count.
std::string ArrangementJson(const Arrangement& arrangement, const std::string& map_path);

}  // namespace mapalign::cli
