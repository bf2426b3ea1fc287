// mapalign-coordinator: tracks alignment jobs, shares their scoring and refinement among the
// live scorers and publishes each job's result (TRANSIENT_LOCAL). What it decides is
// coordinator::JobTable (job_table.h); this node only moves samples between DDS and the
// table: take -> FromWire -> JobTable -> write what it returns.
#include <memory>

#include "mapalign/job_table.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"

namespace mapalign::wire {
namespace {

int Run(const Args& args) {
  const int domain = args.GetInt("domain", 0);
  (void)NodeOptions(args);  // validates --config; each job brings its own options
  const Limits limits;
  Node node(domain);
  Reader& requests = node.Subscribe(kRequestsTopic);
  Reader& arrangements = node.Subscribe(kArrangementsTopic);
  Reader& hypotheses = node.Subscribe(kHypothesesTopic);
  Reader& scores = node.Subscribe(kScoresTopic);
  Reader& scorers = node.Subscribe(kScorersTopic);
  Writer& work = node.Publish(kWorkTopic);
  Writer& results = node.Publish(kResultsTopic);
  coordinator::JobTable table({Log, Drop});

  Log("ready on domain " + std::to_string(domain));
  while (!StopRequested()) {
    node.Wait(50);
    scorers.TakeEach<mapalign_wire_ScorerStatus>([&](const auto& s, const dds_sample_info_t& info) {
      if (!info.valid_data) {
        // Liveliness lost or the scorer left.
        if (info.instance_state != DDS_IST_ALIVE && s.scorer_id != nullptr) {
          table.OnScorerLost(s.scorer_id);
        }
        return;
      }
      ScorerInfo si;
      std::string why;
      if (!FromWire(s, limits, &si, &why)) return Drop(kScorersTopic, why);
      table.OnScorer(si);
    });
    TakeValid<mapalign_wire_AlignmentRequest, Request>(
        requests, limits, [&](Request&& r) { table.OnRequest(r, NowMs()); });
    TakeValid<mapalign_wire_ArrangementSample, ArrangementIn>(
        arrangements, limits, [&](ArrangementIn&& in) {
          table.OnArrangement(std::make_shared<const ArrangementIn>(std::move(in)));
        });
    TakeValid<mapalign_wire_HypothesisBatch, Batch>(
        hypotheses, limits, [&](Batch&& b) { table.OnHypotheses(std::move(b), NowMs()); });
    TakeValid<mapalign_wire_ScoreBatch, Scores>(scores, limits,
                                                [&](Scores&& sc) { table.OnScores(sc); });
    table.Tick(NowMs());

    coordinator::Outbox out = table.TakeOutbox();
    for (const Result& r : out.results) {
      ResultOut sample(r);
      results.Write(sample.sample());
    }
    for (const std::string& job_id : out.results_withdrawn) {
      Result old;  // only the key matters
      old.job_id = job_id;
      old.status = "ok";
      ResultOut key(old);
      results.Unregister(key.sample());
    }
    for (const Batch& key : out.work_withdrawn) {
      BatchOut sample(key);
      work.Unregister(sample.sample());
    }
    for (const Batch& w : out.work) {
      BatchOut sample(w);
      work.Write(sample.sample());
    }
  }
  Log("stopping with " + std::to_string(table.jobs_in_flight()) + " jobs in flight");
  return 0;
}

}  // namespace
}  // namespace mapalign::wire

int main(int argc, char** argv) {
  return mapalign::wire::RunNode("mapalign-coordinator", argc, argv, mapalign::wire::Run,
                                 {"config", "domain"});
}
