// FleetTracker with a fake clock (plain seconds): scheduling, placements, the pairwise graph.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "mapalign/fleet.h"

namespace mapalign::fleet {
namespace {

RobotMap Map(const std::string& robot, uint64_t version, int width = 100, int height = 80) {
  RobotMap m;
  m.robot = robot;
  m.version = version;
  m.stamp_s = double(version) / 10;
  m.width = width;
  m.height = height;
  return m;
}

RobotMap Reference() { return Map("ignored", 0xabc, 200, 150); }

FleetOptions Options() {
  FleetOptions o;
  o.min_interval_s = 2;
  o.min_change = 0.01;
  o.job_timeout_s = 30;
  o.max_in_flight = 4;
  return o;
}

// Confident by default: published at once (FleetOptions::confirm_below).
JobResult Ok(const Job& job, const Transform& t, double score = 0.5, double confidence = 1) {
  JobResult r;
  r.job_id = job.job_id;
  r.aligned = true;
  r.transform = t;
  r.score = score;
  r.confidence = confidence;
  return r;
}

JobResult Failed(const Job& job, const std::string& reason) {
  JobResult r;
  r.job_id = job.job_id;
  r.reason = reason;
  return r;
}

Transform Similar(double scale, double rotation_deg, double tx, double ty) {
  return FromSimilarity({scale, rotation_deg, tx, ty});
}

Transform Inverse(const Transform& t) {
  Transform i;
  EXPECT_TRUE(Invert(t, &i));
  return i;
}

void ExpectTransformNear(const Transform& a, const Transform& b, double tolerance) {
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(a.m[i], b.m[i], tolerance) << "element " << i;
}

Placement PlacementOf(const FleetTracker& tracker, const std::string& robot) {
  for (const Placement& p : tracker.Placements()) {
    if (p.robot == robot) return p;
  }
  ADD_FAILURE() << "no placement of " << robot;
  return {};
}

TEST(FleetTracker, WithoutReferenceNeedsPairwise) {
  EXPECT_THROW(FleetTracker(Options(), std::nullopt), Error);
}

TEST(FleetTracker, FirstVersionsStartAtOnceUpToMaxInFlight) {
  FleetOptions o = Options();
  o.max_in_flight = 2;
  FleetTracker tracker(o, Reference());
  tracker.OnMap(Map("c", 3), 1, 0);
  tracker.OnMap(Map("a", 1), 1, 0);
  tracker.OnMap(Map("b", 2), 1, 0);
  const std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 2u);
  // Never started: by robot id.
  EXPECT_EQ(jobs[0].src, "a");
  EXPECT_EQ(jobs[0].dst, kReference);
  EXPECT_EQ(jobs[0].src_version, 1u);
  EXPECT_EQ(jobs[0].dst_version, 0xabcu);
  EXPECT_EQ(jobs[0].job_id, "fleet/1:a@1->@reference@abc");
  EXPECT_EQ(jobs[1].src, "b");
  EXPECT_EQ(jobs[1].job_id, "fleet/2:b@2->@reference@abc");
  EXPECT_EQ(tracker.jobs_in_flight(), 2u);
  EXPECT_TRUE(tracker.JobsToStart(0).empty());
  tracker.OnResult(Ok(jobs[0], Transform{}), 0.5);
  const std::vector<Job> next = tracker.JobsToStart(0.5);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].src, "c");
  EXPECT_EQ(next[0].job_id, "fleet/3:c@3->@reference@abc");
}

TEST(FleetTracker, IntervalAndChangeAreRespected) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 1u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 0.1);
  // A new version too soon: waits for the interval.
  tracker.OnMap(Map("a", 2), 0.5, 1);
  EXPECT_TRUE(tracker.JobsToStart(1).empty());
  EXPECT_TRUE(tracker.JobsToStart(1.999).empty());
  jobs = tracker.JobsToStart(2);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src_version, 2u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 2.1);
  // Too little change, even long after: not started; more change (against the version last
  // aligned) later: started.
  tracker.OnMap(Map("a", 3), 0.005, 10);
  EXPECT_TRUE(tracker.JobsToStart(10).empty());
  tracker.OnMap(Map("a", 4), 0.02, 11);
  jobs = tracker.JobsToStart(11);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src_version, 4u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 11);
  // The largest change since the last start counts, not the latest.
  tracker.OnMap(Map("a", 5), 0.03, 20);
  tracker.OnMap(Map("a", 6), 0.001, 20.5);
  jobs = tracker.JobsToStart(21);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src_version, 6u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 21);
  // The same version again: nothing to do.
  tracker.OnMap(Map("a", 6), 1, 30);
  EXPECT_TRUE(tracker.JobsToStart(30).empty());
}

TEST(FleetTracker, NewestVersionSupersedesAWaitingOne) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  tracker.OnResult(Ok(jobs[0], Transform{}), 0.1);
  tracker.OnMap(Map("a", 2), 0.5, 0.5);
  tracker.OnMap(Map("a", 3), 0.5, 1);
  EXPECT_TRUE(tracker.JobsToStart(1).empty());
  jobs = tracker.JobsToStart(2);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src_version, 3u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 2.1);
  EXPECT_TRUE(tracker.JobsToStart(100).empty());  // version 2 was never queued
}

TEST(FleetTracker, RunningJobIsNotCancelledAndAnswersItsVersion) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  const std::vector<Job> first = tracker.JobsToStart(0);
  ASSERT_EQ(first.size(), 1u);
  tracker.OnMap(Map("a", 2), 0.5, 1);
  tracker.OnMap(Map("a", 3), 0.5, 3);
  EXPECT_TRUE(tracker.JobsToStart(3).empty());  // one job per robot
  const Transform t = Similar(1, 10, 5, 6);
  tracker.OnResult(Ok(first[0], t, 0.7), 4);
  const Placement p = PlacementOf(tracker, "a");
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 1u);
  EXPECT_EQ(p.stamp_s, 0.1);
  EXPECT_EQ(p.frame, kReference);
  EXPECT_EQ(p.to_frame.m, t.m);
  EXPECT_EQ(p.score, 0.7);
  const std::vector<Job> next = tracker.JobsToStart(4);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].src_version, 3u);
}

TEST(FleetTracker, EveryRobotIsServedUnderOverload) {
  FleetOptions o = Options();
  o.max_in_flight = 2;
  FleetTracker tracker(o, Reference());
  const int robots = 10;
  std::map<std::string, std::vector<int>> starts;  // robot -> steps it was started at
  uint64_t version = 1;
  const int steps = 60;
  for (int step = 0; step < steps; ++step) {
    const double now = step;
    for (int r = 0; r < robots; ++r) {
      tracker.OnMap(Map("robot" + std::to_string(r), version++), 1, now);
    }
    const std::vector<Job> jobs = tracker.JobsToStart(now);
    EXPECT_EQ(jobs.size(), 2u) << "step " << step;
    for (const Job& job : jobs) {
      starts[job.src].push_back(step);
      tracker.OnResult(Ok(job, Transform{}), now + 0.5);
    }
  }
  ASSERT_EQ(starts.size(), size_t(robots));
  // Round robin: 10 robots, 2 jobs a step, so each robot every 5 steps, first within 5.
  for (const auto& [robot, at] : starts) {
    ASSERT_FALSE(at.empty());
    EXPECT_LT(at.front(), 5) << robot;
    for (size_t i = 1; i < at.size(); ++i) EXPECT_LE(at[i] - at[i - 1], 5) << robot;
    EXPECT_GE(at.size(), size_t(steps / 5)) << robot;
  }
}

TEST(FleetTracker, ExpiredJobsAreRetriedAndTheirResultsIgnored) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  const std::vector<Job> first = tracker.JobsToStart(0);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_TRUE(tracker.ExpireJobs(29.9).empty());
  const std::vector<Job> expired = tracker.ExpireJobs(30);
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_EQ(expired[0].job_id, first[0].job_id);
  EXPECT_EQ(tracker.jobs_in_flight(), 0u);
  // The late result of the expired job is ignored.
  tracker.OnResult(Ok(first[0], Transform{}), 31);
  EXPECT_EQ(PlacementOf(tracker, "a").status, "pending");
  const std::vector<Job> retry = tracker.JobsToStart(31);
  ASSERT_EQ(retry.size(), 1u);
  EXPECT_EQ(retry[0].src_version, 1u);
  EXPECT_NE(retry[0].job_id, first[0].job_id);
  tracker.OnResult(Ok(retry[0], Transform{}), 32);
  EXPECT_EQ(PlacementOf(tracker, "a").status, "ok");
}

TEST(FleetTracker, LostJobFreesItsRobotAndItsPlace) {
  FleetOptions o = Options();
  o.max_in_flight = 1;
  FleetTracker tracker(o, Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  tracker.OnMap(Map("b", 2), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src, "a");
  tracker.OnResult(Ok(jobs[0], Transform{}), 0.5);  // jobs take 0.5 s
  const std::vector<Job> b = tracker.JobsToStart(1);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].src, "b");
  // b's job never answers. Presumed lost after max(min_interval 2, 4 x 0.5) s, not after the
  // 30 s timeout.
  tracker.OnMap(Map("a", 3), 0.5, 2);
  EXPECT_TRUE(tracker.PresumeLost(2.9).empty());
  EXPECT_TRUE(tracker.JobsToStart(2.9).empty());  // its one place is b's
  const std::vector<Job> lost = tracker.PresumeLost(3);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].job_id, b[0].job_id);
  EXPECT_TRUE(tracker.PresumeLost(3.1).empty());  // once
  EXPECT_EQ(tracker.jobs_in_flight(), 1u);
  EXPECT_EQ(tracker.jobs_presumed_lost(), 1u);
  // The place is free again: a (waited longest) goes, then b's version again.
  jobs = tracker.JobsToStart(3);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].src, "a");
  tracker.OnResult(Ok(jobs[0], Transform{}), 3.5);
  const std::vector<Job> retry = tracker.JobsToStart(3.5);
  ASSERT_EQ(retry.size(), 1u);
  EXPECT_EQ(retry[0].src, "b");
  EXPECT_EQ(retry[0].src_version, 2u);
  EXPECT_NE(retry[0].job_id, b[0].job_id);
  EXPECT_EQ(tracker.jobs_in_flight(), 2u);
  // Still one job holding b, whatever its versions.
  tracker.OnMap(Map("b", 4), 1, 6);
  EXPECT_TRUE(tracker.JobsToStart(6).empty());
  // The lost job's late answer still places b; the retry timing out changes nothing.
  const Transform t = Similar(1, 3, 2, 1);
  tracker.OnResult(Ok(b[0], t), 7);
  EXPECT_EQ(PlacementOf(tracker, "b").status, "ok");
  EXPECT_EQ(PlacementOf(tracker, "b").version, 2u);
  EXPECT_EQ(PlacementOf(tracker, "b").to_frame.m, t.m);
  const std::vector<Job> expired = tracker.ExpireJobs(40);
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_EQ(expired[0].job_id, retry[0].job_id);
  EXPECT_EQ(PlacementOf(tracker, "b").to_frame.m, t.m);
}

TEST(FleetTracker, PipelineTimeoutIsRetriedNotAnAnswer) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  tracker.OnResult(Ok(jobs[0], Similar(1, 4, 0, 0)), 1);
  tracker.OnMap(Map("a", 2), 1, 2);
  jobs = tracker.JobsToStart(2);
  ASSERT_EQ(jobs.size(), 1u);
  JobResult timeout = Failed(jobs[0], "timeout: timed out after 30000 ms");
  timeout.timed_out = true;
  tracker.OnResult(timeout, 32);
  const Placement p = PlacementOf(tracker, "a");
  EXPECT_EQ(p.version, 1u);
  EXPECT_EQ(p.reason, "");
  const std::vector<Job> retry = tracker.JobsToStart(32);
  ASSERT_EQ(retry.size(), 1u);
  EXPECT_EQ(retry[0].src_version, 2u);
  // Not a duration to compare with: the next job is not presumed lost after 4 x 30 s only.
  tracker.OnResult(Ok(retry[0], Transform{}), 33);
  tracker.OnMap(Map("a", 3), 1, 35);
  const std::vector<Job> third = tracker.JobsToStart(35);
  ASSERT_EQ(third.size(), 1u);
  EXPECT_EQ(tracker.PresumeLost(39).size(), 1u);
}

TEST(FleetTracker, LateAnswerOfALostJobDoesNotReplaceANewerOne) {
  for (const bool newer_first : {true, false}) {
    FleetTracker tracker(Options(), Reference());
    tracker.OnMap(Map("a", 1), 1, 0);
    std::vector<Job> jobs = tracker.JobsToStart(0);
    tracker.OnResult(Ok(jobs[0], Transform{}), 1);
    tracker.OnMap(Map("a", 2), 1, 2);
    const std::vector<Job> old = tracker.JobsToStart(2);
    ASSERT_EQ(old.size(), 1u);
    ASSERT_EQ(tracker.PresumeLost(6).size(), 1u);
    tracker.OnMap(Map("a", 3), 1, 6);
    const std::vector<Job> newer = tracker.JobsToStart(6);
    ASSERT_EQ(newer.size(), 1u);
    EXPECT_EQ(newer[0].src_version, 3u);
    const Transform t_old = Similar(1, 1, 0, 0), t_new = Similar(1, 2, 0, 0);
    if (newer_first) {
      tracker.OnResult(Ok(newer[0], t_new), 7);
      tracker.OnResult(Ok(old[0], t_old), 8);
    } else {
      tracker.OnResult(Ok(old[0], t_old), 7);
      EXPECT_EQ(PlacementOf(tracker, "a").version, 2u);
      tracker.OnResult(Ok(newer[0], t_new), 8);
    }
    const Placement p = PlacementOf(tracker, "a");
    EXPECT_EQ(p.version, 3u) << newer_first;
    EXPECT_EQ(p.to_frame.m, t_new.m) << newer_first;
    EXPECT_EQ(tracker.jobs_in_flight(), 0u);
  }
}

TEST(FleetTracker, AtMostTwiceMaxInFlightJobsArePresumedLost) {
  FleetOptions o = Options();
  o.max_in_flight = 2;
  FleetTracker tracker(o, Reference());
  for (const char* r : {"a", "b", "c", "d", "e", "f", "g", "h"}) tracker.OnMap(Map(r, 1), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 2u);
  tracker.OnResult(Ok(jobs[0], Transform{}), 0.5);
  tracker.OnResult(Ok(jobs[1], Transform{}), 0.5);
  // From now on nothing answers.
  ASSERT_EQ(tracker.JobsToStart(1).size(), 2u);
  EXPECT_EQ(tracker.PresumeLost(3).size(), 2u);
  ASSERT_EQ(tracker.JobsToStart(3).size(), 2u);
  EXPECT_EQ(tracker.PresumeLost(5).size(), 2u);
  ASSERT_EQ(tracker.JobsToStart(5).size(), 2u);
  // Four presumed lost already: the next two wait for their timeout and keep their places.
  EXPECT_TRUE(tracker.PresumeLost(10).empty());
  EXPECT_TRUE(tracker.JobsToStart(10).empty());
  EXPECT_EQ(tracker.jobs_in_flight(), 6u);
  EXPECT_EQ(tracker.jobs_presumed_lost(), 4u);
  // The first lost ones time out (started at 1): room to presume others lost.
  EXPECT_EQ(tracker.ExpireJobs(31).size(), 2u);
  EXPECT_EQ(tracker.PresumeLost(31).size(), 2u);
  EXPECT_EQ(tracker.JobsToStart(31).size(), 2u);
  EXPECT_EQ(tracker.jobs_in_flight(), 6u);
}

// A pipeline that answers every job in 0.5 s but loses one job in 300 and, once, four in a
// row and a fifth soon after (what a 64-robot run saw): the longest time a robot goes without
// a job started for it, over 300 s of 16 robots publishing every second (as many jobs as the
// four places take).
double LongestWaitWithLostJobs(double lost_factor, size_t* most_outstanding) {
  FleetOptions o = Options();
  o.lost_factor = lost_factor;
  FleetTracker tracker(o, Reference());
  std::map<std::string, std::vector<double>> starts;
  std::map<double, std::vector<Job>> answers;  // due time -> jobs
  uint64_t version = 1, started = 0;
  *most_outstanding = 0;
  for (int tick = 0; tick <= 3000; ++tick) {
    const double now = tick / 10.0;
    if (tick % 10 == 0) {
      for (int r = 0; r < 16; ++r)
        tracker.OnMap(Map("robot" + std::to_string(r), version++), 1, now);
    }
    while (!answers.empty() && answers.begin()->first <= now + 1e-9) {
      for (const Job& job : answers.begin()->second) tracker.OnResult(Ok(job, Transform{}), now);
      answers.erase(answers.begin());
    }
    tracker.ExpireJobs(now);
    tracker.PresumeLost(now);
    for (const Job& job : tracker.JobsToStart(now)) {
      starts[job.src].push_back(now);
      const bool lost =
          started % 300 == 7 || (started >= 1000 && started < 1004) || started == 1050;
      ++started;
      if (!lost) answers[now + 0.5].push_back(job);
    }
    *most_outstanding = std::max(*most_outstanding, tracker.jobs_in_flight());
    EXPECT_LE(tracker.jobs_in_flight() - tracker.jobs_presumed_lost(), o.max_in_flight);
  }
  EXPECT_EQ(starts.size(), 16u);
  double longest = 0;
  for (const auto& [robot, at] : starts) {
    for (size_t i = 1; i < at.size(); ++i) longest = std::max(longest, at[i] - at[i - 1]);
  }
  return longest;
}

TEST(FleetTracker, NoRobotWaitsForTheTimeoutOfALostJob) {
  size_t outstanding = 0;
  // Presumed lost after 2 s (min_interval; 4 x 0.5 s): a robot whose job was lost goes again
  // within a few seconds, and four lost at once do not stall the fleet.
  EXPECT_LT(LongestWaitWithLostJobs(4, &outstanding), 10);
  EXPECT_LE(outstanding, 3 * Options().max_in_flight);
  // Without it, a robot whose job was lost waits for the 30 s timeout (and four lost at once
  // hold every place: the whole fleet waits).
  EXPECT_GE(LongestWaitWithLostJobs(0, &outstanding), 30);
}

TEST(FleetTracker, RobotsInLineAreThoseJobsToStartTakesNext) {
  FleetOptions o = Options();
  o.max_in_flight = 2;
  FleetTracker tracker(o, Reference());
  for (const char* r : {"a", "b", "c", "d"}) tracker.OnMap(Map(r, 1), 1, 0);
  const std::set<std::string> none;
  EXPECT_EQ(tracker.RobotsInLine(0, none), (std::vector<std::string>{"a", "b"}));
  std::vector<Job> jobs = tracker.JobsToStart(0);            // a, b
  EXPECT_TRUE(tracker.RobotsInLine(0, {"c", "d"}).empty());  // no place free
  tracker.OnResult(Ok(jobs[0], Transform{}), 1);
  tracker.OnResult(Ok(jobs[1], Transform{}), 1);
  jobs = tracker.JobsToStart(1);  // c, d
  tracker.OnResult(Ok(jobs[0], Transform{}), 2);
  tracker.OnResult(Ok(jobs[1], Transform{}), 2);
  // All aligned, nothing newer known: nobody in line, unless a newer map waits to be decoded;
  // then in JobsToStart's order (a and b started first, so waited longest), once past the
  // interval.
  EXPECT_TRUE(tracker.RobotsInLine(3, none).empty());
  EXPECT_TRUE(tracker.RobotsInLine(1.5, {"a", "c", "d"}).empty());
  EXPECT_EQ(tracker.RobotsInLine(3, {"d", "c", "a"}), (std::vector<std::string>{"a", "c"}));
  // A robot known to have changed is in line without a waiting map.
  tracker.OnMap(Map("d", 2), 1, 3);
  EXPECT_EQ(tracker.RobotsInLine(3, {"c"}), (std::vector<std::string>{"c", "d"}));
  EXPECT_EQ(tracker.RobotsInLine(3, {"a", "c"}), (std::vector<std::string>{"a", "c"}));
}

TEST(FleetTracker, UnknownAndDuplicateResultsAreIgnored) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  const std::vector<Job> jobs = tracker.JobsToStart(0);
  JobResult unknown = Ok(jobs[0], Similar(2, 0, 0, 0));
  unknown.job_id = "fleet/99:a@1->@reference@abc";
  tracker.OnResult(unknown, 1);
  EXPECT_EQ(tracker.jobs_in_flight(), 1u);
  EXPECT_EQ(PlacementOf(tracker, "a").status, "pending");
  const Transform t = Similar(1, 0, 3, 4);
  tracker.OnResult(Ok(jobs[0], t), 1);
  tracker.OnResult(Failed(jobs[0], "duplicate"), 2);
  const Placement p = PlacementOf(tracker, "a");
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.to_frame.m, t.m);
  EXPECT_EQ(p.reason, "");
}

TEST(FleetTracker, FailedNewerVersionKeepsTheOldOkPlacement) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  tracker.OnMap(Map("b", 7), 1, 0);
  std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 2u);
  const Transform t = Similar(1, 5, 1, 2);
  tracker.OnResult(Ok(jobs[0], t, 0.6), 1);
  tracker.OnResult(Failed(jobs[1], "no region pairs"), 1);
  Placement b = PlacementOf(tracker, "b");
  EXPECT_EQ(b.status, "no_alignment");
  EXPECT_EQ(b.version, 7u);
  EXPECT_EQ(b.reason, "no region pairs");

  tracker.OnMap(Map("a", 2), 0.5, 5);
  jobs = tracker.JobsToStart(5);
  ASSERT_EQ(jobs.size(), 1u);
  tracker.OnResult(Failed(jobs[0], "score too low"), 6);
  const Placement a = PlacementOf(tracker, "a");
  EXPECT_EQ(a.status, "ok");
  EXPECT_EQ(a.version, 1u);
  EXPECT_EQ(a.to_frame.m, t.m);
  EXPECT_EQ(a.score, 0.6);
  EXPECT_EQ(a.reason, "score too low");
  // A failed version is not retried until a newer one comes.
  EXPECT_TRUE(tracker.JobsToStart(100).empty());
}

TEST(FleetTracker, GoneRobotIsStaleUntilItsNextMapOrWriter) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  const std::vector<Job> jobs = tracker.JobsToStart(0);
  tracker.OnResult(Ok(jobs[0], Transform{}), 1);
  tracker.OnRobotGone("a", 2);
  tracker.OnRobotGone("nobody", 2);
  Placement p = PlacementOf(tracker, "a");
  EXPECT_TRUE(p.stale);
  EXPECT_EQ(p.status, "ok");
  tracker.OnMap(Map("a", 1), 0, 3);
  EXPECT_FALSE(PlacementOf(tracker, "a").stale);
  // Gone again, then back with the same map (no OnMap: the node has it): not stale, still
  // placed.
  tracker.OnRobotGone("a", 4);
  EXPECT_TRUE(PlacementOf(tracker, "a").stale);
  tracker.OnRobotBack("a", 5);
  tracker.OnRobotBack("nobody", 5);
  p = PlacementOf(tracker, "a");
  EXPECT_FALSE(p.stale);
  EXPECT_EQ(p.status, "ok");
}

TEST(FleetTracker, TakeChangedPlacementsReturnsOnlyChanges) {
  FleetTracker tracker(Options(), Reference());
  tracker.OnMap(Map("b", 2), 1, 0);
  tracker.OnMap(Map("a", 1), 1, 0);
  std::vector<Placement> changed = tracker.TakeChangedPlacements();
  ASSERT_EQ(changed.size(), 2u);
  EXPECT_EQ(changed[0].robot, "a");
  EXPECT_EQ(changed[0].status, "pending");
  EXPECT_EQ(changed[1].robot, "b");
  EXPECT_TRUE(tracker.TakeChangedPlacements().empty());
  const std::vector<Job> jobs = tracker.JobsToStart(0);
  EXPECT_TRUE(tracker.TakeChangedPlacements().empty());
  tracker.OnResult(Ok(jobs[1], Transform{}), 1);  // b
  changed = tracker.TakeChangedPlacements();
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_EQ(changed[0].robot, "b");
  EXPECT_EQ(changed[0].status, "ok");
  tracker.OnRobotGone("b", 2);
  changed = tracker.TakeChangedPlacements();
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_TRUE(changed[0].stale);
  EXPECT_TRUE(tracker.TakeChangedPlacements().empty());
}

// Confirmation (FleetOptions::confirm_below): one version of a robot's map answered at a time,
// each a new version that changed enough.
class Confirmation : public ::testing::Test {
 protected:
  // Version `version` of robot a (to_own: its pixels -> a's own frame) answered with `t` at
  // `confidence`, at time `now`; returns a's placement then.
  Placement Answer(uint64_t version, const Transform& t, double confidence, double now,
                   const Transform& to_own = Transform{}) {
    RobotMap m = Map("a", version);
    m.to_own_frame = to_own;
    tracker_.OnMap(m, 0.5, now);
    const std::vector<Job> jobs = tracker_.JobsToStart(now);
    EXPECT_EQ(jobs.size(), 1u);
    if (!jobs.empty()) tracker_.OnResult(Ok(jobs[0], t, 0.5, confidence), now);
    for (const Placement& p : tracker_.TakeChangedPlacements()) published_.push_back(p);
    return PlacementOf(tracker_, "a");
  }
  FleetTracker tracker_{Options(), Reference()};
  std::vector<Placement> published_;  // every placement of a that changed, in order
  const Transform right_ = Similar(1.2, 30, 40, 10);
  const Transform wrong_ = Similar(1.2, 120, 90, 60);
};

TEST_F(Confirmation, UnconfidentAnswerWaitsForALaterVersionThatAgrees) {
  Placement p = Answer(1, right_, 0.95, 0);
  EXPECT_EQ(p.status, "pending");
  EXPECT_NE(p.reason.find("version 1 aligned at confidence 0.95 (below 0.99): waiting for a "
                          "later version to agree"),
            std::string::npos)
      << p.reason;
  p = Answer(2, right_, 0.9, 3);
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 2u);
  EXPECT_EQ(p.to_frame.m, right_.m);
  EXPECT_EQ(p.reason, "");
  // A confident answer is published at once.
  EXPECT_EQ(Answer(3, right_, 0.995, 6).version, 3u);
}

TEST_F(Confirmation, AnswerThatALaterVersionContradictsIsNeverPublished) {
  EXPECT_EQ(Answer(1, wrong_, 0.97, 0).status, "pending");
  EXPECT_EQ(Answer(2, right_, 0.9, 3).status, "pending");  // disagrees with version 1
  const Placement p = Answer(3, right_, 0.9, 6);
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 3u);
  for (const Placement& q : published_) EXPECT_NE(q.to_frame.m, wrong_.m) << q.version;
}

TEST_F(Confirmation, PlacedRobotMovesOnlyOnceTheNewPlaceIsConfirmed) {
  Answer(1, wrong_, 0.999, 0);
  Placement p = Answer(2, right_, 0.9, 3);
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 1u);
  EXPECT_EQ(p.to_frame.m, wrong_.m);
  EXPECT_NE(p.reason.find("waiting for a later version"), std::string::npos) << p.reason;
  p = Answer(3, right_, 0.9, 6);
  EXPECT_EQ(p.version, 3u);
  EXPECT_EQ(p.to_frame.m, right_.m);
  // An answer that agrees with the placement published confirms itself.
  EXPECT_EQ(Answer(4, right_, 0.8, 9).version, 4u);
}

TEST_F(Confirmation, VersionsAreComparedInTheRobotsOwnFrame) {
  // Version 2's raster grew by 30 px on the left and 40 px at the top: its pixel (x, y) is
  // version 1's (x - 30, y - 40), and the same placement has another pixel transform.
  const Transform grown = Similar(1, 0, -30, -40);
  EXPECT_EQ(Answer(1, right_, 0.9, 0).status, "pending");
  Placement p = Answer(2, Compose(right_, grown), 0.9, 3, grown);
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 2u);
  // Version 1's pixel transform for version 3 (raster as version 2's) is 60 px off.
  p = Answer(3, right_, 0.9, 6, grown);
  EXPECT_EQ(p.version, 2u);
  EXPECT_NE(p.reason.find("waiting for a later version"), std::string::npos) << p.reason;
}

TEST_F(Confirmation, UnconfirmedAnswerIsPublishedWhenNothingNewerComes) {
  Answer(1, right_, 0.9, 0);
  tracker_.ReleaseUnconfirmed(14);
  EXPECT_EQ(PlacementOf(tracker_, "a").status, "pending");
  // A newer version waiting to be aligned decides instead.
  tracker_.OnMap(Map("a", 2), 0.5, 10);
  tracker_.ReleaseUnconfirmed(16);
  EXPECT_EQ(PlacementOf(tracker_, "a").status, "pending");
  const std::vector<Job> jobs = tracker_.JobsToStart(16);
  ASSERT_EQ(jobs.size(), 1u);
  tracker_.ReleaseUnconfirmed(17);  // in flight
  EXPECT_EQ(PlacementOf(tracker_, "a").status, "pending");
  tracker_.OnResult(Ok(jobs[0], wrong_, 0.5, 0.9), 18);  // disagrees: waits again
  tracker_.ReleaseUnconfirmed(30);
  EXPECT_EQ(PlacementOf(tracker_, "a").status, "pending");
  tracker_.ReleaseUnconfirmed(33);
  const Placement p = PlacementOf(tracker_, "a");
  EXPECT_EQ(p.status, "ok");
  EXPECT_EQ(p.version, 2u);
  EXPECT_EQ(p.to_frame.m, wrong_.m);
  EXPECT_EQ(p.reason, "unconfirmed: no later version within 15 s");
}

TEST(FleetTracker, SameCallsGiveTheSameJobsAndPlacements) {
  auto run = [] {
    FleetOptions o = Options();
    o.pairwise = true;
    o.max_in_flight = 3;
    FleetTracker tracker(o, std::nullopt);
    std::vector<std::string> log;
    for (int step = 0; step < 10; ++step) {
      for (const char* r : {"x", "y", "z"})
        tracker.OnMap(Map(r, step * 3 + 1 + (*r - 'x')), 1, step);
      for (const Job& job : tracker.JobsToStart(step)) {
        log.push_back(job.job_id);
        tracker.OnResult(Ok(job, Similar(1, step, step, 1), 0.5 + step * 0.01), step);
      }
    }
    return std::make_pair(log, tracker.Placements());
  };
  const auto a = run(), b = run();
  EXPECT_EQ(a.first, b.first);
  ASSERT_EQ(a.second.size(), b.second.size());
  for (size_t i = 0; i < a.second.size(); ++i) EXPECT_TRUE(a.second[i] == b.second[i]);
}

// Pairwise: robots whose true poses (robot px -> world px) are known; a pair job gets the exact
// relative transform src -> dst.
class Pairwise : public ::testing::Test {
 protected:
  void Answer(FleetTracker* tracker, double now, const std::map<std::string, double>& scores = {},
              const std::map<std::string, Transform>& wrong = {}) {
    // Answered at once, so every pair gets its turn within max_in_flight per call.
    for (std::vector<Job> jobs; !(jobs = tracker->JobsToStart(now)).empty();) {
      for (const Job& job : jobs) {
        const std::string pair = job.src + "-" + job.dst;
        Transform t = Compose(Inverse(world_.at(job.dst)), world_.at(job.src));
        if (wrong.count(pair)) t = wrong.at(pair);
        const auto s = scores.find(pair);
        tracker->OnResult(Ok(job, t, s == scores.end() ? 0.5 : s->second), now);
      }
    }
  }
  // Where robot sits in frame's pixels, by the truth.
  Transform Truth(const std::string& robot, const std::string& frame) const {
    return Compose(Inverse(world_.at(frame)), world_.at(robot));
  }
  std::map<std::string, Transform> world_ = {{"a", Similar(1, 0, 0, 0)},
                                             {"b", Similar(1.2, 30, 50, -20)},
                                             {"c", Similar(0.8, -45, -30, 70)},
                                             {"d", Similar(1.1, 90, 120, 40)},
                                             {kReference, Similar(0.5, 10, 5, 5)}};
};

TEST_F(Pairwise, ComposedPlacementsMatchTheTruth) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  for (const char* r : {"c", "a", "b"}) tracker.OnMap(Map(r, 1), 1, 0);
  Answer(&tracker, 0, {{"a-b", 0.9}, {"b-c", 0.8}, {"a-c", 0.3}});
  const std::vector<Placement> placements = tracker.Placements();
  ASSERT_EQ(placements.size(), 3u);
  for (const Placement& p : placements) {
    EXPECT_EQ(p.status, "ok") << p.robot;
    EXPECT_EQ(p.frame, "a");
    ExpectTransformNear(p.to_frame, Truth(p.robot, "a"), 1e-9);
  }
  EXPECT_EQ(placements[0].score, 1);
  EXPECT_EQ(placements[1].score, 0.9);
  EXPECT_EQ(placements[2].score, 0.8);  // c through b: the smallest score on its path
}

TEST_F(Pairwise, WrongEdgeOnACycleIsRejected) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  for (const char* r : {"a", "b", "c", "d"}) tracker.OnMap(Map(r, 1), 1, 0);
  // b -> d off by 200 px, the least confident edge of every cycle it is on.
  Transform off = Truth("b", "d");
  off.m[2] += 200;
  Answer(&tracker, 0,
         {{"a-b", 0.9}, {"a-c", 0.85}, {"a-d", 0.8}, {"b-c", 0.7}, {"c-d", 0.6}, {"b-d", 0.55}},
         {{"b-d", off}});
  for (const Placement& p : tracker.Placements()) {
    EXPECT_EQ(p.status, "ok") << p.robot;
    EXPECT_EQ(p.frame, "a");
    ExpectTransformNear(p.to_frame, Truth(p.robot, "a"), 1e-9);
  }
}

TEST_F(Pairwise, WrongTreeEdgeIsRejectedThroughItsCycles) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  for (const char* r : {"a", "b", "c", "d"}) tracker.OnMap(Map(r, 1), 1, 0);
  // a -> d off by 200 px is the most confident edge, so the spanning tree takes it; the cycles
  // through b-d and c-d both disagree, and a-d is the edge they share.
  Transform off = Truth("a", "d");
  off.m[5] -= 200;
  Answer(&tracker, 0,
         {{"a-b", 0.9}, {"a-c", 0.85}, {"a-d", 0.95}, {"b-c", 0.7}, {"c-d", 0.6}, {"b-d", 0.55}},
         {{"a-d", off}});
  for (const Placement& p : tracker.Placements()) {
    EXPECT_EQ(p.status, "ok") << p.robot;
    ExpectTransformNear(p.to_frame, Truth(p.robot, "a"), 1e-9);
  }
  EXPECT_EQ(PlacementOf(tracker, "d").score, 0.6);  // through c
}

TEST_F(Pairwise, LargestComponentIsTheFrame) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  for (const char* r : {"a", "b", "c", "d"}) tracker.OnMap(Map(r, 1), 1, 0);
  for (const Job& job : tracker.JobsToStart(0)) {
    // Only b, c, d see each other.
    if (job.src == "a") {
      tracker.OnResult(Failed(job, "no overlap"), 0);
    } else {
      tracker.OnResult(Ok(job, Truth(job.src, job.dst)), 0);
    }
  }
  // max_in_flight 4 of 6 pairs: the rest next.
  for (const Job& job : tracker.JobsToStart(0)) {
    if (job.src == "a") {
      tracker.OnResult(Failed(job, "no overlap"), 0);
    } else {
      tracker.OnResult(Ok(job, Truth(job.src, job.dst)), 0);
    }
  }
  const Placement a = PlacementOf(tracker, "a");
  EXPECT_EQ(a.status, "unconnected");
  EXPECT_NE(a.reason.find("no overlap"), std::string::npos) << a.reason;
  for (const char* r : {"b", "c", "d"}) {
    const Placement p = PlacementOf(tracker, r);
    EXPECT_EQ(p.status, "ok");
    EXPECT_EQ(p.frame, "b");
    ExpectTransformNear(p.to_frame, Truth(r, "b"), 1e-9);
  }
}

TEST_F(Pairwise, WithReferenceARobotIsPlacedThroughAnother) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, Reference());
  tracker.OnMap(Map("a", 1), 1, 0);
  tracker.OnMap(Map("b", 1), 1, 0);
  const std::vector<Job> jobs = tracker.JobsToStart(0);
  ASSERT_EQ(jobs.size(), 3u);  // a -> reference, a -> b, b -> reference
  for (const Job& job : jobs) {
    if (job.src == "b" && job.dst == kReference) {
      tracker.OnResult(Failed(job, "too little of the building"), 0);
    } else {
      tracker.OnResult(Ok(job, Truth(job.src, job.dst)), 0);
    }
  }
  for (const char* r : {"a", "b"}) {
    const Placement p = PlacementOf(tracker, r);
    EXPECT_EQ(p.status, "ok") << r;
    EXPECT_EQ(p.frame, kReference);
    ExpectTransformNear(p.to_frame, Truth(r, kReference), 1e-9);
  }
}

TEST_F(Pairwise, NewVersionsRealignTheirPairs) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  tracker.OnMap(Map("a", 1), 1, 0);
  tracker.OnMap(Map("b", 1), 1, 0);
  tracker.OnMap(Map("c", 1), 1, 0);
  Answer(&tracker, 0);
  EXPECT_TRUE(tracker.JobsToStart(10).empty());
  tracker.OnMap(Map("b", 2), 0.5, 10);
  const std::vector<Job> jobs = tracker.JobsToStart(10);
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[0].src + "-" + jobs[0].dst, "a-b");
  EXPECT_EQ(jobs[0].dst_version, 2u);
  EXPECT_EQ(jobs[1].src + "-" + jobs[1].dst, "b-c");
  EXPECT_EQ(jobs[1].src_version, 2u);
}

TEST_F(Pairwise, EdgesOnDifferentVersionsComposeInTheRobotsOwnFrames) {
  FleetOptions o = Options();
  o.pairwise = true;
  FleetTracker tracker(o, std::nullopt);
  for (const char* r : {"a", "b", "c"}) tracker.OnMap(Map(r, 1), 1, 0);
  Answer(&tracker, 0, {{"a-b", 0.9}, {"b-c", 0.8}, {"a-c", 0.3}});
  // b's version 2 grew by 30 px on the left and 40 px at the top (its pixel (x, y) is version
  // 1's (x - 30, y - 40)), and the map is larger: only b-c is aligned again, with b@2.
  const Transform grown = Similar(1, 0, -30, -40);
  RobotMap b2 = Map("b", 2, 130, 120);
  b2.to_own_frame = grown;
  tracker.OnMap(b2, 0.5, 10);
  for (const Job& job : tracker.JobsToStart(10)) {
    ASSERT_EQ(job.src + "-" + job.dst, job.src == "a" ? "a-b" : "b-c");
    if (job.src == "a") continue;  // a-b's new answer never comes: a's edge stays on b@1
    const Transform b2_to_c = Compose(Truth("b", "c"), grown);
    tracker.OnResult(Ok(job, b2_to_c, 0.8), 10);
  }
  // c hangs off b through the b@2 edge, b off a through the b@1 edge: composed in b's own
  // frame, c lands where it is; composed in pixels it would be 50 px off.
  const Placement c = PlacementOf(tracker, "c");
  EXPECT_EQ(c.status, "ok");
  EXPECT_EQ(c.frame, "a");
  ExpectTransformNear(c.to_frame, Truth("c", "a"), 1e-9);
  // The cycle a-b@1, b@2-c, a-c agrees: nothing was rejected for the origin's move.
  EXPECT_EQ(c.score, 0.8);
}

TEST(ChangedFraction, CountsDifferingPixels) {
  MapImage a;
  a.width = 4, a.height = 2;
  a.pixels.assign(8, 255);
  MapImage b = a;
  b.pixels[3] = 0;
  b.pixels[5] = 127;
  EXPECT_EQ(ChangedFraction(a, a), 0);
  EXPECT_EQ(ChangedFraction(a, b), 0.25);
  MapImage c = a;
  c.width = 2, c.height = 4;
  EXPECT_EQ(ChangedFraction(a, c), 1);
  EXPECT_EQ(ChangedFraction(a, MapImage{}), 1);
  EXPECT_EQ(ChangedFraction(MapImage{}, MapImage{}), 1);
}

}  // namespace
}  // namespace mapalign::fleet
