// DDS Security (README "Security") with real processes: a secure pipeline answers as `align`
// does; security_probe (the plain Cyclone C API) plays the intruder without credentials, with
// a valid identity of the wrong role, and with a certificate of another CA; a packet capture of
// a secure job holds none of its payload. The test credentials come from
// configs/secure/make-test-credentials.sh, made once per build directory (skipped without
// openssl).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>

#include "cluster.h"

namespace mapalign::testing {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The credentials directory, made on first use by whichever test gets there first, or ""
// when openssl is missing. Tests run in parallel processes: the check and the making happen
// under a lock, so that no test replaces the credentials another test's nodes are using
// (a client started later with another CA's certificates could not join them).
// `sros2`: the SROS 2 variant (make-test-credentials.sh --sros2), in a directory of its own.
std::string Credentials(bool sros2 = false) {
  if (std::system("command -v openssl > /dev/null 2>&1") != 0) return "";
  const std::string dir = std::string(MAPALIGN_TEST_CREDENTIALS_DIR) + (sros2 ? "-sros2" : "");
  const int lock = open((dir + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (lock < 0 || flock(lock, LOCK_EX) != 0) {
    ADD_FAILURE() << "cannot lock " << dir << ".lock";
    if (lock >= 0) close(lock);
    return "";
  }
  struct stat st {};
  // Remade when a month old: the test certificates last a year.
  const bool fresh = stat((dir + "/client/cert.pem").c_str(), &st) == 0 &&
                     std::time(nullptr) - st.st_mtime < 30 * 86400;
  std::string made = dir;
  if (!fresh) {
    const std::string tmp = dir + ".tmp" + std::to_string(getpid());
    const std::string cmd = "'" MAPALIGN_SOURCE_DIR "/configs/secure/make-test-credentials.sh' '" +
                            tmp + "'" + (sros2 ? " --sros2" : "") + " > '" + tmp + ".log' 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      ADD_FAILURE() << "make-test-credentials.sh failed: " << Slurp(tmp + ".log");
      made = "";
    } else {
      std::remove((tmp + ".log").c_str());
      (void)std::system(("rm -rf '" + dir + "'").c_str());
      if (std::rename(tmp.c_str(), dir.c_str()) != 0) {
        ADD_FAILURE() << "cannot rename " << tmp << " to " << dir;
        made = "";
      }
    }
  }
  flock(lock, LOCK_UN);
  close(lock);
  return made;
}

#define REQUIRE_CREDENTIALS(dir) REQUIRE_CREDENTIALS_OF(dir, false)
#define REQUIRE_CREDENTIALS_OF(dir, sros2)                                 \
  const std::string dir = Credentials(sros2);                              \
  if (dir.empty()) {                                                       \
    if (!::testing::Test::HasFailure()) GTEST_SKIP() << "openssl missing"; \
    return;                                                                \
  }

void StartSecurePipeline(Cluster& c, const std::string& keys, int scorers) {
  c.Start("mapalign-coordinator", {"--secure", keys}, "coordinator");
  c.Start("mapalign-interpreter", {"--secure", keys}, "interpreter");
  c.Start("mapalign-hypothesizer", {"--secure", keys}, "hypothesizer");
  for (int i = 0; i < scorers; ++i) {
    c.Start("mapalign-scorer", {"--secure", keys}, "scorer" + std::to_string(i + 1));
  }
}

// Runs security_probe on the cluster's domain and returns its stdout.
std::string Probe(Cluster& c, const std::vector<std::string>& args, int wait_ms,
                  const std::string& log) {
  std::vector<std::string> all{"--wait-ms", std::to_string(wait_ms)};
  all.insert(all.end(), args.begin(), args.end());
  const Finished f = c.Wait(c.Start("security_probe", all, log), 30);
  EXPECT_EQ(f.exit_code, 0) << f.out << f.err;
  return f.out;
}

std::vector<std::string> Submit(const Cluster& c, const std::pair<std::string, std::string>& pair,
                                const std::string& keys) {
  return {"submit",   pair.first, pair.second, "--domain", std::to_string(c.domain()),
          "--secure", keys,       "--timeout", "30"};
}

TEST(Security, SecurePipelineAnswersAsAlignAndTheRogueGetsNothing) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(90, "secure_pipeline");
  const auto pair = WritePair(c.dir(), 1);
  const Finished want = c.RunCli({"align", pair.first, pair.second});
  ASSERT_EQ(want.exit_code, 0) << want.err;
  StartSecurePipeline(c, keys, 1);
  // The rogue laptop: no credentials. It reads every input and output of the pipeline and
  // writes a plausible request, map, work batch, score batch and result, during the job.
  const pid_t rogue =
      c.Start("security_probe",
              {"--wait-ms", "5000", "read:mapalign/maps", "read:mapalign/requests",
               "read:mapalign/arrangements", "read:mapalign/work", "read:mapalign/results",
               "read:mapalign/status", "write:mapalign/requests", "write:mapalign/maps",
               "write:mapalign/work", "write:mapalign/scores", "write:mapalign/results"},
              "rogue");
  const Finished got = c.RunCli(Submit(c, pair, keys));
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), WithoutTimes(want.out));
  const Finished r = c.Wait(rogue, 30);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Its entities are its own (rc=0), but nothing of the pipeline matches them.
  for (const char* topic : {"maps", "requests", "arrangements", "work", "results", "status"}) {
    EXPECT_NE(r.out.find("read mapalign/" + std::string(topic) + " rc=0 matched=0 samples=0"),
              std::string::npos)
        << r.out;
  }
  for (const char* topic : {"requests", "maps", "work", "scores", "results"}) {
    EXPECT_NE(r.out.find("write mapalign/" + std::string(topic) + " rc=0 matched=0"),
              std::string::npos)
        << r.out;
  }
  // Its samples changed nothing: no node saw them (not even to drop them), and the pipeline
  // answers the next job as align does.
  for (const char* node : {"coordinator", "interpreter", "hypothesizer", "scorer1"}) {
    EXPECT_EQ(Count(c.Log(node), "rogue"), 0) << node << ": " << c.Log(node);
    EXPECT_EQ(Count(c.Log(node), "dropped"), 0) << node << ": " << c.Log(node);
  }
  const Finished again = c.RunCli(Submit(c, pair, keys));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(WithoutTimes(again.out), WithoutTimes(want.out));
}

TEST(Security, AValidIdentityWithTheWrongRoleCannotWrite) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(91, "secure_roles");
  // A scorer publishes scores (the control) but not results or work; a client publishes
  // requests and maps but not work, scores or results. -13: DDS_RETCODE_NOT_ALLOWED_BY_SECURITY.
  const std::string scorer = Probe(c,
                                   {"--secure", keys + "/scorer", "write:mapalign/scores",
                                    "write:mapalign/results", "write:mapalign/work"},
                                   100, "scorer_probe");
  EXPECT_NE(scorer.find("write mapalign/scores rc=0"), std::string::npos) << scorer;
  EXPECT_NE(scorer.find("write mapalign/results rc=-13"), std::string::npos) << scorer;
  EXPECT_NE(scorer.find("write mapalign/work rc=-13"), std::string::npos) << scorer;
  const std::string client =
      Probe(c,
            {"--secure", keys + "/client", "write:mapalign/requests", "write:mapalign/maps",
             "write:mapalign/work", "write:mapalign/scores", "write:mapalign/results"},
            100, "client_probe");
  EXPECT_NE(client.find("write mapalign/requests rc=0"), std::string::npos) << client;
  EXPECT_NE(client.find("write mapalign/maps rc=0"), std::string::npos) << client;
  EXPECT_NE(client.find("write mapalign/work rc=-13"), std::string::npos) << client;
  EXPECT_NE(client.find("write mapalign/scores rc=-13"), std::string::npos) << client;
  EXPECT_NE(client.find("write mapalign/results rc=-13"), std::string::npos) << client;
  // The nodes themselves: a scorer identity given to a coordinator cannot set it up.
  const Finished wrong =
      c.Wait(c.Start("mapalign-coordinator", {"--secure", keys + "/scorer", "--journal", "none"},
                     "wrong_coordinator"),
             20);
  EXPECT_EQ(wrong.exit_code, 3) << wrong.err;
  EXPECT_NE(wrong.err.find("not allowed by the permissions of " + keys + "/scorer"),
            std::string::npos)
      << wrong.err;
}

TEST(Security, ACertificateOfAnotherCaIsRejected) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(92, "secure_other_ca");
  c.Start("mapalign-coordinator", {"--secure", keys, "--journal", "none"}, "coordinator");
  ASSERT_TRUE(c.WaitForLog("coordinator", "ready on domain", 1, 20)) << c.Log("coordinator");
  // The control: the client identity reads the coordinator's status (written every second).
  const std::string client =
      Probe(c, {"--secure", keys + "/client", "read:mapalign/status"}, 2500, "client_probe");
  EXPECT_NE(client.find("read mapalign/status rc=0 matched=1 samples="), std::string::npos)
      << client;
  EXPECT_EQ(client.find("samples=0"), std::string::npos) << client;
  // The intruder: a certificate from another CA (and permissions that would allow this): the
  // handshake fails, so it matches nothing and its request goes nowhere.
  const std::string intruder =
      Probe(c, {"--secure", keys + "/intruder", "read:mapalign/status", "write:mapalign/requests"},
            2500, "intruder_probe");
  EXPECT_NE(intruder.find("read mapalign/status rc=0 matched=0 samples=0"), std::string::npos)
      << intruder;
  EXPECT_NE(intruder.find("write mapalign/requests rc=0 matched=0"), std::string::npos) << intruder;
  EXPECT_EQ(Count(c.Log("coordinator"), "rogue"), 0) << c.Log("coordinator");
}

// Robots' ROS 2 maps under the default governance: open, so a robot without credentials still
// reaches the fleet (the fleet's identity reads it).
TEST(Security, RobotsRosMapsAreOpenByDefault) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(96, "secure_ros_open");
  const pid_t fleet = c.Start(
      "security_probe", {"--wait-ms", "8000", "--secure", keys + "/fleet", "read:rt/robot1/map"},
      "fleet_probe");
  const std::string robot = Probe(c, {"write:rt/robot1/map"}, 5000, "robot_probe");
  const Finished f = c.Wait(fleet, 30);
  ASSERT_EQ(f.exit_code, 0) << f.out << f.err;
  // matched counts at the end, after the robot has gone: what it sent is what shows.
  EXPECT_NE(f.out.find("read rt/robot1/map rc=0 matched="), std::string::npos) << f.out;
  EXPECT_EQ(f.out.find("samples=0"), std::string::npos) << f.out;
  EXPECT_NE(robot.find("write rt/robot1/map rc=0 matched=1"), std::string::npos) << robot;
}

// The SROS 2 variant (make-test-credentials.sh --sros2): rt/* is protected like the rest. A robot
// without credentials matches nothing; a robot identity's map reaches the fleet.
TEST(Security, UnderSros2OnlyARobotIdentityReachesTheFleet) {
  REQUIRE_CREDENTIALS_OF(keys, true);
  Cluster c(97, "secure_ros_sros2");
  const pid_t fleet = c.Start(
      "security_probe", {"--wait-ms", "12000", "--secure", keys + "/fleet", "read:rt/robot1/map"},
      "fleet_probe");
  const std::string rogue = Probe(c, {"write:rt/robot1/map"}, 2500, "rogue");
  EXPECT_NE(rogue.find("write rt/robot1/map rc=0 matched=0"), std::string::npos) << rogue;
  const std::string robot =
      Probe(c, {"--secure", keys + "/robot", "write:rt/robot1/map"}, 5000, "robot_probe");
  EXPECT_NE(robot.find("write rt/robot1/map rc=0 matched=1"), std::string::npos) << robot;
  const Finished f = c.Wait(fleet, 30);
  ASSERT_EQ(f.exit_code, 0) << f.out << f.err;
  EXPECT_NE(f.out.find("read rt/robot1/map rc=0 matched="), std::string::npos) << f.out;
  EXPECT_EQ(f.out.find("samples=0"), std::string::npos) << f.out;  // the robot's, not the rogue's
}

TEST(Security, MissingOrBrokenCredentialsAreExit3NamingTheFile) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(93, "secure_files");
  const std::string none = c.dir() + "/no-such-dir";
  const Finished node = c.Wait(c.Start("mapalign-scorer", {"--secure", none}, "scorer"), 20);
  EXPECT_EQ(node.exit_code, 3) << node.err;
  EXPECT_NE(node.err.find(none + ": not a directory of DDS Security credentials"),
            std::string::npos)
      << node.err;
  // A copy of the client's identity with its key cut short.
  const std::string broken = c.dir() + "/broken";
  ASSERT_EQ(std::system(("cp -r '" + keys + "/client' '" + broken + "'").c_str()), 0);
  { std::ofstream(broken + "/key.pem") << "-----BEGIN CERT"; }
  const Finished submit = c.RunCli({"submit", "a.png", "b.png", "--secure", broken});
  EXPECT_EQ(submit.exit_code, 3) << submit.err;
  EXPECT_NE(submit.err.find(broken + "/key.pem: not a PEM private key"), std::string::npos)
      << submit.err;
  // launch checks every role's identity before it starts anything.
  const std::string partial = c.dir() + "/partial";
  ASSERT_EQ(std::system(("mkdir -p '" + partial + "' && cp -r '" + keys + "/coordinator' '" + keys +
                         "/interpreter' '" + partial + "/'")
                            .c_str()),
            0);
  const Finished launch = c.RunCli(
      {"launch", "--domain", std::to_string(c.domain()), "--secure", partial, "--journal", "none"});
  EXPECT_EQ(launch.exit_code, 3) << launch.err;
  EXPECT_NE(launch.err.find(partial + "/hypothesizer: missing"), std::string::npos) << launch.err;
}

// Cyclone writes every packet it sends and receives to a pcap file when told to
// (Tracing/PacketCaptureFile): the capture of a job whose map ids carry a marker holds the
// marker in clear without security, and nowhere with it.
TEST(Security, ACaptureOfASecureJobHoldsNoReadablePayload) {
  REQUIRE_CREDENTIALS(keys);
  Cluster c(94, "secure_capture");
  const std::string dir = c.dir() + "/PlainTextMarker7319";
  ASSERT_EQ(mkdir(dir.c_str(), 0755), 0);
  const auto pair = WritePair(dir, 2);
  StartSecurePipeline(c, keys, 1);
  const char* loopback = std::getenv("CYCLONEDDS_URI");
  ASSERT_NE(loopback, nullptr);
  const std::string base = loopback;
  auto capture_to = [&](const std::string& pcap) {
    setenv("CYCLONEDDS_URI",
           (base + ",<CycloneDDS><Domain Id=\"any\"><Tracing><PacketCaptureFile>" + pcap +
            "</PacketCaptureFile></Tracing></Domain></CycloneDDS>")
               .c_str(),
           1);
  };
  const std::string secure_pcap = c.dir() + "/secure.pcap";
  capture_to(secure_pcap);
  const Finished got = c.RunCli(Submit(c, pair, keys));
  setenv("CYCLONEDDS_URI", base.c_str(), 1);
  ASSERT_EQ(got.exit_code, 0) << got.err;
  const std::string secure = Slurp(secure_pcap);
  EXPECT_GT(secure.size(), 100000u);  // the maps went out (deflated, encrypted)
  EXPECT_EQ(secure.find("PlainTextMarker7319"), std::string::npos);
  // (Topic names do appear: the handshake sends the permissions document in clear.)

  // The control: the same job on a plain pipeline, captured the same way.
  Cluster plain(95, "plain_capture");
  plain.StartPipeline(1);
  const std::string plain_pcap = c.dir() + "/plain.pcap";
  capture_to(plain_pcap);
  const Finished open = plain.RunCli({"submit", pair.first, pair.second, "--domain",
                                      std::to_string(plain.domain()), "--timeout", "30"});
  setenv("CYCLONEDDS_URI", base.c_str(), 1);
  ASSERT_EQ(open.exit_code, 0) << open.err;
  EXPECT_NE(Slurp(plain_pcap).find("PlainTextMarker7319"), std::string::npos);
}

}  // namespace
}  // namespace mapalign::testing
