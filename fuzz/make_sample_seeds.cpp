// Writes fuzz/corpus/fuzz_samples/: one valid serialized sample per input topic (the layout
// fuzz_samples reads: topic index, CDR version, payload), built with the wire layer's own *Out
// classes from a small synthetic map and its arrangement. Run once; the files are committed.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "mapalign/wire/convert.h"
#include "mapalign/wire/messages.h"
#include "square_room.h"

using namespace mapalign;

namespace {
std::string dir;

void Save(int topic, const dds_topic_descriptor_t* desc, const void* sample, const char* name) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);
  dds_stream_write(&os, static_cast<const char*>(sample), desc->m_ops);
  std::ofstream f(dir + "/" + name, std::ios::binary);
  f.put(static_cast<char>(topic));
  f.put(0);  // XCDR1
  f.write(reinterpret_cast<const char*>(os.m_buffer), os.m_index);
  dds_ostream_fini(&os);
}

}  // namespace

int main(int argc, char** argv) {
  dir = argc > 1 ? argv[1] : "fuzz/corpus/fuzz_samples";
  MapImage map;
  map.width = map.height = 16;
  map.pixels.assign(256, 255);
  for (int i = 0; i < 16; ++i) map.pixels[i] = map.pixels[15 * 16 + i] = 0;
  wire::MapOut m("m", wire::ContentVersion(map), map);
  Save(0, &mapalign_wire_MapSample_desc, m.sample(), "map");
  wire::ArrangementOut a({"m", 1, 7}, fuzz::SquareRoom(), 1.0);
  Save(1, &mapalign_wire_ArrangementSample_desc, a.sample(), "arrangement");
  wire::Request r;
  r.job_id = "j";
  r.src_map_id = r.dst_map_id = "m";
  r.timeout_ms = 1000;
  r.config = "refinement { gate_px: 15 }";
  wire::RequestOut ro(r);
  Save(2, &mapalign_wire_AlignmentRequest_desc, ro.sample(), "request");
  wire::Batch b;
  b.job_id = "j";
  b.src_map_id = b.dst_map_id = "m";
  Hypothesis h;
  h.id = 1;
  h.transform.m = {1, 0, 2, 0, 1, 3};
  b.hypotheses = {h};
  b.round = 1;
  wire::BatchOut bo(b);
  Save(3, &mapalign_wire_HypothesisBatch_desc, bo.sample(), "batch");
  b.round = wire::kRefineRound;
  b.start_scores = {0.5};
  b.options = "refinement { gate_px: 15 }";
  wire::BatchOut refine(b);
  Save(3, &mapalign_wire_HypothesisBatch_desc, refine.sample(), "batch_refine");
  wire::Scores sc;
  sc.job_id = "j";
  sc.scorer_id = "s";
  sc.round = 1;
  sc.scores = {{1, 0.75}};
  wire::ScoresOut so(sc);
  Save(4, &mapalign_wire_ScoreBatch_desc, so.sample(), "scores");
  wire::Result res;
  res.job_id = "j";
  res.status = "error";
  wire::ResultOut reo(res);
  Save(5, &mapalign_wire_AlignmentResultSample_desc, reo.sample(), "result");
  OccupancyGrid grid;
  grid.width = grid.height = 8;
  grid.frame.resolution = 0.05;
  grid.cells.assign(64, 0);
  wire::OccupancyGridOut go(grid, {1, 2});
  Save(8, &nav_msgs_msg_dds__OccupancyGrid__desc, go.sample(), "occupancy_grid");
  wire::ScorerInfo info;
  info.scorer_id = "s";
  info.host = "h";
  info.pid = 7;
  wire::ScorerOut sio(info);
  Save(6, &mapalign_wire_ScorerStatus_desc, sio.sample(), "scorer_status");
  wire::NodeStatusRecord ns;
  ns.node_id = "n";
  ns.kind = "scorer";
  ns.oldest_jobs = {{"j", 1.5}};
  ns.drops = {{"mapalign/work", "bad", 2}};
  wire::NodeStatusOut nso(ns);
  Save(7, &mapalign_wire_NodeStatus_desc, nso.sample(), "node_status");
  wire::RobotMapOut rm("r1", map, std::nullopt, {1, 2});
  Save(9, &mapalign_wire_RobotMapSample_desc, rm.sample(), "robot_map");
  wire::PlacementRecord p;
  p.robot = "r1";
  p.version = 1;
  p.status = "ok";
  p.frame = "layout";
  wire::PlacementOut po(p);
  Save(10, &mapalign_wire_PlacementSample_desc, po.sample(), "placement");
  std::printf("seeds written to %s\n", dir.c_str());
  return 0;
}
