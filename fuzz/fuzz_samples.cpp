// Every DDS input topic: bytes -> Cyclone's own receive path for the topic's type (normalize:
// the validation a sample from the network gets, then deserialize) -> FromWire (mapalign's
// validation of every sample) -> the stage code that consumes it. The first byte picks the
// topic, the second the CDR version; the rest is the serialized payload.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_common.h"
#include "mapalign/formats.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/scorer.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/messages.h"
#include "square_room.h"

namespace {

using namespace mapalign;

wire::Limits SmallLimits() {
  wire::Limits l;
  l.max_pixels = 256 * 256;
  l.max_faces = 200;
  l.max_polygon_vertices = 1000;
  l.max_points = 20000;
  l.max_batch = 10000;
  return l;
}

const wire::Limits kLimits = SmallLimits();
const proto::AlignOptions kOptions = fuzz::SmallOptions();

void Options(const std::string& text) {
  proto::AlignOptions o;
  std::string why;
  (void)wire::OptionsFromText(text, &o, &why);
}

void Consume(const mapalign_wire_MapSample& s) {
  MapImage map;
  std::string why;
  if (!wire::FromWire(s, kLimits, &map, &why)) return;
  if (map.pixels.size() != size_t(map.width) * map.height) __builtin_trap();
}

void Consume(const mapalign_wire_ArrangementSample& s) {
  wire::ArrangementIn a;
  std::string why;
  if (!wire::FromWire(s, kLimits, &a, &why) || !a.error.empty()) return;
  // Hypotheses grow with the square of the faces: the stage code runs on small arrangements
  // (FromWire above has checked the whole sample against kLimits).
  if (a.arrangement.faces.size() > 32 || a.arrangement.wall_points.size() > 2000 ||
      a.arrangement.free_points.size() > 2000)
    return;
  // What a hypothesizer and a scorer do with it: hypotheses, match scores, refinement.
  fuzz::ExpectRefusalOrSuccess([&] {
    const HypothesisSet hs = Hypothesize(a.arrangement, a.arrangement, kOptions.hypothesizer());
    const ScoringContext scoring(a.arrangement, a.arrangement);
    const Transform identity;
    const double score = scoring.MatchScore(identity);
    const RefinementContext refine(a.arrangement, a.arrangement, kOptions.refinement());
    (void)refine.Refine(scoring, 0, identity, score);
    (void)hs;
  });
}

void Consume(const mapalign_wire_AlignmentRequest& s) {
  wire::Request r;
  std::string why;
  if (wire::FromWire(s, kLimits, &r, &why)) Options(r.config);
}

const Arrangement kSquare = fuzz::SquareRoom();

void Consume(const mapalign_wire_HypothesisBatch& s) {
  wire::Batch b;
  std::string why;
  if (!wire::FromWire(s, kLimits, &b, &why)) return;
  // What a scorer does with work: score the hypotheses' transforms (rounds 1, 2) or refine them
  // from their start scores with the batch's options (round 3). The first 16 only: speed.
  if (b.hypotheses.size() > 16) b.hypotheses.resize(16);
  static const ScoringContext scoring(kSquare, kSquare);
  // The batch's own options are parsed and validated (a refused text ends the batch, as in
  // the scorer), but refinement runs with the small ones: valid options may legitimately ask
  // for seconds of work per candidate, which the fuzzer would report as a timeout.
  if (!b.options.empty()) {
    proto::AlignOptions parsed;
    if (!wire::OptionsFromText(b.options, &parsed, &why)) return;
  }
  fuzz::ExpectRefusalOrSuccess([&] {
    if (b.round != wire::kRefineRound) {
      (void)ScoreAll(scoring, b.hypotheses, 1);
      return;
    }
    const RefinementContext refine(kSquare, kSquare, kOptions.refinement());
    for (size_t i = 0; i < b.hypotheses.size() && i < b.start_scores.size(); ++i)
      (void)refine.Refine(scoring, b.hypotheses[i].id, b.hypotheses[i].transform,
                          b.start_scores[i]);
  });
}

void Consume(const mapalign_wire_ScoreBatch& s) {
  wire::Scores out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

void Consume(const mapalign_wire_AlignmentResultSample& s) {
  wire::Result out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

void Consume(const mapalign_wire_ScorerStatus& s) {
  wire::ScorerInfo out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

void Consume(const mapalign_wire_NodeStatus& s) {
  wire::NodeStatusRecord out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

void Consume(const nav_msgs_msg_dds__OccupancyGrid_& s) {
  OccupancyGrid grid;
  wire::RosTime stamp;
  std::string why;
  if (!wire::FromWire(s, kLimits, &grid, &stamp, &why)) return;
  fuzz::ExpectRefusalOrSuccess([&] { (void)GridToImage(grid, "fuzz"); });
}

void Consume(const mapalign_wire_RobotMapSample& s) {
  wire::RobotMapIn out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

void Consume(const mapalign_wire_PlacementSample& s) {
  wire::PlacementRecord out;
  std::string why;
  (void)wire::FromWire(s, kLimits, &out, &why);
}

struct Topic {
  const dds_topic_descriptor_t* desc;
  void (*consume)(const void*);
};

template <class T>
void Call(const void* sample) {
  Consume(*static_cast<const T*>(sample));
}

const Topic kTopics[] = {
    {&mapalign_wire_MapSample_desc, Call<mapalign_wire_MapSample>},
    {&mapalign_wire_ArrangementSample_desc, Call<mapalign_wire_ArrangementSample>},
    {&mapalign_wire_AlignmentRequest_desc, Call<mapalign_wire_AlignmentRequest>},
    {&mapalign_wire_HypothesisBatch_desc, Call<mapalign_wire_HypothesisBatch>},
    {&mapalign_wire_ScoreBatch_desc, Call<mapalign_wire_ScoreBatch>},
    {&mapalign_wire_AlignmentResultSample_desc, Call<mapalign_wire_AlignmentResultSample>},
    {&mapalign_wire_ScorerStatus_desc, Call<mapalign_wire_ScorerStatus>},
    {&mapalign_wire_NodeStatus_desc, Call<mapalign_wire_NodeStatus>},
    {&nav_msgs_msg_dds__OccupancyGrid__desc, Call<nav_msgs_msg_dds__OccupancyGrid_>},
    {&mapalign_wire_RobotMapSample_desc, Call<mapalign_wire_RobotMapSample>},
    {&mapalign_wire_PlacementSample_desc, Call<mapalign_wire_PlacementSample>},
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const Topic& topic = kTopics[data[0] % std::size(kTopics)];
  const uint32_t xcdr = (data[1] & 1) ? 2 : 1;
  const uint32_t n = static_cast<uint32_t>(size - 2);
  // Cyclone normalizes in place, in an 8-aligned receive buffer.
  std::vector<uint64_t> buffer((n + 7) / 8 + 1, 0);
  std::memcpy(buffer.data(), data + 2, n);
  uint32_t offset = 0;
  if (!dds_stream_normalize_data(reinterpret_cast<char*>(buffer.data()), &offset, n, false, xcdr,
                                 topic.desc->m_ops))
    return 0;
  void* sample = calloc(1, topic.desc->m_size);
  dds_istream_t is;
  dds_istream_init(&is, n, buffer.data(), xcdr);
  dds_stream_read(&is, static_cast<char*>(sample), topic.desc->m_ops);
  dds_istream_fini(&is);
  topic.consume(sample);
  dds_stream_free_sample(sample, topic.desc->m_ops);
  free(sample);
  return 0;
}
