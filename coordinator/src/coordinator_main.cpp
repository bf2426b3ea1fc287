// mapalign-coordinator: tracks alignment jobs, shares their scoring and refinement among the
// live scorers and publishes each job's result (TRANSIENT_LOCAL). What it decides is
// coordinator::JobTable (job_table.h); this node only moves samples between DDS and the
// table: take -> FromWire -> JobTable -> write what it returns. With a journal (--journal or
// the config's coordinator.journal) a restarted coordinator resumes the jobs in flight and
// republishes the results (journal.h).
#include <unistd.h>

#include <chrono>
#include <memory>
#include <random>

#include "mapalign/job_table.h"
#include "mapalign/journal.h"
#include "mapalign/wire/dds_node.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/status.h"

namespace mapalign::wire {
namespace {

// Unique per process start: the scorers tell this coordinator's batches from those of the
// process before it (which counted attempts from 0 too).
uint64_t NewIncarnation() {
  std::random_device device;
  const uint64_t random = (uint64_t{device()} << 32) ^ device();
  const uint64_t now =
      static_cast<uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  return random ^ now ^ (static_cast<uint64_t>(getpid()) << 16);
}

int Run(const Args& args) {
  ReleaseFreedMemoryBeyond(kFreedMemoryKept);
  const int domain = args.GetInt("domain", 0);
  // Its own limits come from --config (each job brings its own options for the stages).
  const proto::AlignOptions options = NodeOptions(args);
  Limits limits;
  limits.max_pixels = options.interpreter().max_pixels();
  const std::string journal_path = args.Get("journal", options.coordinator().journal());
  std::unique_ptr<coordinator::Journal> journal;
  if (!journal_path.empty() && journal_path != "none") {
    journal = coordinator::OpenSqliteJournal(journal_path);
  }
  const uint64_t incarnation = NewIncarnation();

  Node node(domain);
  Reader& requests = node.Subscribe(kRequestsTopic);
  Reader& arrangements = node.Subscribe(kArrangementsTopic);
  Reader& hypotheses = node.Subscribe(kHypothesesTopic);
  Reader& scores = node.Subscribe(kScoresTopic);
  Reader& scorers = node.Subscribe(kScorersTopic);
  Writer& work = node.Publish(kWorkTopic);
  Writer& results = node.Publish(kResultsTopic);
  coordinator::JobTable table({Log, Drop}, journal.get(), incarnation);
  KeySlots<BatchId> work_slots;
  KeySlots<ResultId> result_slots;
  // Deadlines are absolute times on the wall clock, so that they survive a restart.
  table.Recover(WallMs());
  StatusPublisher status(node.participant(), "coordinator", options);

  Log("ready on domain " + std::to_string(domain) + ", journal " +
      (journal ? journal_path : std::string("in memory")));
  while (!StopRequested()) {
    node.Wait(50);
    scorers.TakeEach<mapalign_wire_ScorerStatus>([&](const auto& s, const dds_sample_info_t& info) {
      Guarded(kScorersTopic, [&] {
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
    });
    TakeValid<mapalign_wire_AlignmentRequest, Request>(
        requests, limits, [&](Request&& r) { table.OnRequest(r, WallMs()); });
    TakeArrangements(
        arrangements, limits,
        [&](ArrangementIn&& in) {
          table.OnArrangement(std::make_shared<const ArrangementIn>(std::move(in)));
        },
        [&](const ArrangementKey& key) { table.OnArrangementWithdrawn(key); });
    TakeValid<mapalign_wire_HypothesisBatch, Batch>(
        hypotheses, limits, [&](Batch&& b) { table.OnHypotheses(std::move(b), WallMs()); });
    TakeValid<mapalign_wire_ScoreBatch, Scores>(scores, limits,
                                                [&](Scores&& sc) { table.OnScores(sc); });
    table.Tick(WallMs());

    coordinator::Outbox out = table.TakeOutbox();
    status.CountResults(out.results.size());
    // The table's times are wall-clock ms (they survive a restart); the status ages are taken
    // on the monotonic clock.
    std::vector<std::pair<std::string, double>> starts = table.JobStarts();
    const double wall_to_monotonic = NowMs() - WallMs();
    for (auto& start : starts) start.second += wall_to_monotonic;
    status.SetJobs(table.jobs_in_flight(), std::move(starts));
    for (Result& r : out.results) {
      r.slot = result_slots.Acquire(IdOf(r));
      ResultOut sample(r);
      results.Write(sample.sample());
    }
    for (const auto& [job_id, client] : out.results_withdrawn) {
      Result old;  // only the key matters
      old.job_id = job_id;
      old.client = client;
      old.status = "ok";
      if (!result_slots.Release(IdOf(old), &old.slot)) continue;
      ResultOut key(old);
      results.Unregister(key.sample());
    }
    for (Batch key : out.work_withdrawn) {
      if (!work_slots.Release(IdOf(key), &key.slot)) continue;
      BatchOut sample(key);
      work.Unregister(sample.sample());
    }
    for (Batch& w : out.work) {
      w.slot = work_slots.Acquire(IdOf(w));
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
                                 {"config", "domain", "journal"});
}
