// The SQLite journal on disk: what is written is there, bit for bit, after the file is opened
// again (as a restarted coordinator opens it), in WAL mode.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "mapalign/journal.h"
#include "scratch_dir.h"

namespace mapalign::coordinator {
namespace {

std::string TempPath() { return testing::ScratchDir("journal_test") + "/journal.sqlite"; }

bool Exists(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0;
}

TEST(SqliteJournal, JobsAndResultsSurviveReopening) {
  const std::string path = TempPath();
  wire::Result result;
  result.job_id = "j1";
  result.client = "client one";
  result.status = "ok";
  result.src_map_id = "a.png";
  result.src_version = 0xfedcba9876543210ull;
  result.dst_map_id = "b.png";
  result.dst_version = 3;
  result.result.aligned = true;
  result.result.transform.m = {1.0 / 3, -0.1, 1e-300, 0.25, 7, -123.456789012345678};
  result.result.score = 0.1 + 0.2;
  result.result.hypothesis_id = 36;
  result.result.hypotheses_generated = 224;
  result.result.hypotheses_kept = 74;
  result.result.hypotheses_scored = 70;
  result.result.src_faces = 7;
  result.result.dst_faces = 8;
  result.result.times.total_ms = 133.25;
  result.result.has_estimate = true;
  result.result.confidence = 0.875;
  result.result.features.runner_up = 0.125;
  result.result.features.faces = 1.0 / 7;
  result.result.features.conflict = 1.0 / 9;
  result.result.features.rival_conflict = 1.0 / 11;
  result.result.features.reverse_conflict = 1.0 / 13;
  result.result.features.dst_structure = 1.0 / 17;
  result.scorers_used = 2;
  {
    std::unique_ptr<Journal> j = OpenSqliteJournal(path);
    EXPECT_TRUE(Exists(path + "-wal"));  // WAL mode
    JournaledJob job;
    job.request.job_id = "j1";
    job.request.client = "client one";
    job.request.src_map_id = "a.png";
    job.request.src_version = 0xfedcba9876543210ull;
    job.request.config = "scorer { threads: 1 }";
    job.request.timeout_ms = 5000;
    job.start_ms = 1.7e12 + 0.5;
    job.deadline_ms = job.start_ms + 5000;
    j->AddJob(job);
    job.request.job_id = "j2";
    j->AddJob(job);
    j->AddResult(result);
    EXPECT_EQ(j->ClientOf("j2").value_or(""), "client one");
    EXPECT_FALSE(j->ClientOf("j3").has_value());
  }
  std::unique_ptr<Journal> j = OpenSqliteJournal(path);
  const std::vector<JournaledJob> in_flight = j->InFlight();
  ASSERT_EQ(in_flight.size(), 1u);
  EXPECT_EQ(in_flight[0].request.job_id, "j2");
  EXPECT_EQ(in_flight[0].request.src_version, 0xfedcba9876543210ull);
  EXPECT_EQ(in_flight[0].request.config, "scorer { threads: 1 }");
  EXPECT_EQ(in_flight[0].request.timeout_ms, 5000u);
  EXPECT_EQ(in_flight[0].deadline_ms, 1.7e12 + 0.5 + 5000);
  EXPECT_TRUE(j->Finished("j1"));
  EXPECT_FALSE(j->Finished("j2"));
  const std::vector<wire::Result> latest = j->LatestResults(10);
  ASSERT_EQ(latest.size(), 1u);
  const wire::Result& r = latest[0];
  EXPECT_EQ(r.job_id, "j1");
  EXPECT_EQ(r.client, "client one");
  EXPECT_EQ(r.status, "ok");
  EXPECT_EQ(r.src_version, result.src_version);
  EXPECT_EQ(r.result.transform.m, result.result.transform.m);  // bit-exact
  EXPECT_EQ(r.result.score, result.result.score);
  EXPECT_EQ(r.result.hypotheses_scored, 70u);
  EXPECT_EQ(r.result.times.total_ms, 133.25);
  EXPECT_TRUE(r.result.has_estimate);
  EXPECT_EQ(r.result.confidence, 0.875);
  EXPECT_EQ(r.result.features.runner_up, 0.125);
  EXPECT_EQ(r.result.features.faces, 1.0 / 7);
  EXPECT_EQ(r.result.features.conflict, 1.0 / 9);
  EXPECT_EQ(r.result.features.rival_conflict, 1.0 / 11);
  EXPECT_EQ(r.result.features.reverse_conflict, 1.0 / 13);
  EXPECT_EQ(r.result.features.dst_structure, 1.0 / 17);
  EXPECT_EQ(r.scorers_used, 2u);
  // A second result for the same job never replaces the first.
  wire::Result other = result;
  other.status = "timeout";
  j->AddResult(other);
  EXPECT_EQ(j->LatestResults(10).at(0).status, "ok");
  j.reset();
}

TEST(SqliteJournal, UnusablePathIsAnErrorNamingIt) {
  try {
    OpenSqliteJournal("/nonexistent-dir/journal.sqlite");
    FAIL() << "opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/journal.sqlite"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mapalign::coordinator
