// JSON text of results, shared by the CLI and the distributed pipeline so that both print the
// same thing. Doubles are printed with %.17g (round-trip exact): two runs can be compared
// bit for bit on their text.
#pragma once

#include <string>

#include "mapalign.pb.h"
#include "mapalign/core.h"

namespace mapalign::cli {

// A JSON number (%.17g; non-finite values become null), and a quoted, escaped JSON string.
std::string JsonNumber(double value);
std::string JsonString(const std::string& text);

// The 3x3 matrix [[a,b,tx],[c,d,ty],[0,0,1]] (source px -> destination px, gt.json's convention).
std::string MatrixJson(const Transform& transform);

// The object `mapalign align` prints, on one line:
// {"status":"ok"|"no_alignment","reason":...,"src":...,"dst":...,"matrix":[[...],[...],[0,0,1]]
//  (null when not aligned),"similarity":{"scale","rotation_deg","tx","ty"} (null when not
//  aligned),"score","hypothesis_id","hypotheses":{"generated","kept","scored"},
//  "faces":{"src","dst"},"times_ms":{"interpret_src","interpret_dst","hypothesize","score",
//  "select","total"}}
std::string AlignmentJson(const AlignmentResult& result, const std::string& src_path,
                          const std::string& dst_path);

// The same result as the protobuf record (idl/mapalign.proto, AlignmentRecord), and its text in
// the protobuf JSON mapping (field names as in the .proto, every field printed): the form for
// programs that read results with protobuf. The matrix is 9 numbers, row-major.
proto::AlignmentRecord AlignmentRecordOf(const AlignmentResult& result, const std::string& src_path,
                                         const std::string& dst_path);
std::string AlignmentRecordJson(const AlignmentResult& result, const std::string& src_path,
                                const std::string& dst_path);

// The arrangement `mapalign interpret` prints: image size, orientations, lines, walls, faces
// (polygon, area, occupancy, center, ombb, weight, neighbors), and the wall point count.
std::string ArrangementJson(const Arrangement& arrangement, const std::string& map_path);

}  // namespace mapalign::cli
