// The pipeline across hosts: network namespaces stand in for machines (`ip netns`, a bridge,
// one veth "eth0" per host, addresses 10.77.0.x inside the namespaces only). Host A runs the
// coordinator, interpreter and hypothesizer, hosts B and C a scorer each, host D the client;
// every process uses configs/cyclonedds/lan.xml with the variables the README gives. Needs root
// (CI runs as root); skipped with the reason when not root or when the namespaces, bridge or
// veths cannot be made (a container without the rights). The namespaces are deleted when the
// test ends, passed or failed, and stale ones of dead runs at the start.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>

#include "cluster.h"

namespace mapalign::testing {
namespace {

constexpr const char* kPrefix = "mapalign-hosts-";

// Runs a shell command; its output (both streams) in *out. True on exit status 0.
bool Sh(const std::string& command, std::string* out = nullptr) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return false;
  std::string text;
  char buffer[512];
  while (fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  const int status = pclose(pipe);
  if (out != nullptr) *out = text;
  return status == 0;
}

// Namespaces <prefix>a..d (hosts) and <prefix>net (the bridge "br0" joining them). Host k's
// interface is eth0 with 10.77.0.(k+1)/24; lo is up (lan.xml lists 127.0.0.1 as a peer).
class Hosts {
 public:
  Hosts() : prefix_(kPrefix + std::to_string(getpid()) + "-") {
    RemoveStale();
    if (geteuid() != 0) {
      why_ = "needs root to create network namespaces (ip netns add)";
      return;
    }
    std::string out;
    if (!Sh("ip netns add " + prefix_ + "net", &out)) {
      why_ = "ip netns add failed: " + out;
      return;
    }
    created_.push_back(prefix_ + "net");
    const std::string net = "ip -n " + prefix_ + "net ";
    if (!Sh(net + "link add br0 type bridge mcast_snooping 0", &out) ||
        !Sh(net + "link set dev br0 up", &out) || !Sh(net + "link set dev lo up", &out)) {
      why_ = "creating the bridge failed: " + out;
      return;
    }
    for (char h = 'a'; h <= 'd'; ++h) {
      const std::string ns = Name(h);
      if (!Sh("ip netns add " + ns, &out)) {
        why_ = "ip netns add failed: " + out;
        return;
      }
      created_.push_back(ns);
      const std::string in = "ip -n " + ns + " ";
      // Both ends are made inside their namespaces: no name is ever taken in the root one.
      const std::string port = std::string("host-") + h;  // its end on the bridge
      if (!Sh("ip link add eth0 netns " + ns + " type veth peer name " + port + " netns " +
                  prefix_ + "net",
              &out) ||
          !Sh(net + "link set dev " + port + " master br0", &out) ||
          !Sh(net + "link set dev " + port + " up", &out) ||
          !Sh(in + "addr add " + Address(h) + "/24 dev eth0", &out) ||
          !Sh(in + "link set dev eth0 up", &out) || !Sh(in + "link set dev lo up", &out)) {
        why_ = "setting up host " + ns + " failed: " + out;
        return;
      }
    }
    ok_ = true;
  }
  ~Hosts() {
    for (const std::string& ns : created_) Sh("ip netns del " + ns);
  }
  Hosts(const Hosts&) = delete;
  Hosts& operator=(const Hosts&) = delete;

  bool ok() const { return ok_; }
  const std::string& why() const { return why_; }
  std::string Name(char host) const { return prefix_ + std::string(1, host); }
  static std::string Address(char host) { return "10.77.0." + std::to_string(host - 'a' + 1); }
  // `ip link set eth0 up|down` on a host (the cable of a machine pulled out and put back).
  bool Link(char host, bool up) const {
    return Sh("ip -n " + Name(host) + " link set dev eth0 " + (up ? "up" : "down"));
  }
  // A network without multicast: the interfaces say they cannot do it (Cyclone then discovers
  // through the unicast peers only).
  bool NoMulticast() const {
    for (char h = 'a'; h <= 'd'; ++h) {
      if (!Sh("ip -n " + Name(h) + " link set dev eth0 multicast off")) return false;
    }
    return true;
  }

 private:
  // Namespaces left by a run that was killed before its destructor ran.
  static void RemoveStale() {
    std::string list;
    if (!Sh("ip netns list", &list)) return;
    std::istringstream lines(list);
    for (std::string line; std::getline(lines, line);) {
      const std::string name = line.substr(0, line.find(' '));
      if (name.rfind(kPrefix, 0) != 0) continue;
      const pid_t owner = static_cast<pid_t>(std::atol(name.c_str() + std::string(kPrefix).size()));
      if (owner > 0 && owner != getpid() && kill(owner, 0) != 0) Sh("ip netns del " + name);
    }
  }

  std::string prefix_;
  std::vector<std::string> created_;
  bool ok_ = false;
  std::string why_;
};

std::vector<std::string> LanEnv(const std::vector<std::string>& extra) {
  std::vector<std::string> env{"CYCLONEDDS_URI=file://" MAPALIGN_SOURCE_DIR
                               "/configs/cyclonedds/lan.xml",
                               "MAPALIGN_IFACE=eth0"};
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

std::vector<std::string> SubmitArgs(const Cluster& c, const std::pair<std::string, std::string>& p,
                                    double timeout_s) {
  return {"submit",
          p.first,
          p.second,
          "--domain",
          std::to_string(c.domain()),
          "--timeout",
          std::to_string(timeout_s)};
}

std::string Align(Cluster& c, const std::pair<std::string, std::string>& pair) {
  const Finished f = c.RunCli({"align", pair.first, pair.second});
  EXPECT_EQ(f.exit_code, 0) << f.err << f.out;
  return WithoutTimes(f.out);
}

// Scorers slow enough (capacity 1, 150 ms per batch) for a link to be cut in the middle of a job.
const std::vector<std::string> kSlowScorer{"--capacity", "1", "--delay-ms", "150"};

// Multicast discovery on the bridge (the README's first set of commands), a scorer host's link
// cut mid-job and restored.
TEST(Hosts, ScorersOnTwoHostsSurviveALinkCutAndTheHostRejoins) {
  Hosts hosts;
  if (!hosts.ok()) GTEST_SKIP() << "multi-host test skipped: " << hosts.why();
  Cluster c(73, "hosts_multicast");
  const auto pair = WritePair(c.dir(), 1);
  const std::string want = Align(c, pair);

  const auto env = LanEnv({});
  c.StartIn(hosts.Name('a'), env, "mapalign-coordinator", {}, "coordinator");
  c.StartIn(hosts.Name('a'), env, "mapalign-interpreter", {}, "interpreter");
  c.StartIn(hosts.Name('a'), env, "mapalign-hypothesizer", {}, "hypothesizer");
  std::vector<std::string> b_args = kSlowScorer, c_args = kSlowScorer;
  b_args.insert(b_args.end(), {"--id", "scorer-b"});
  c_args.insert(c_args.end(), {"--id", "scorer-c"});
  c.StartIn(hosts.Name('b'), env, "mapalign-scorer", b_args, "scorer_b");
  c.StartIn(hosts.Name('c'), env, "mapalign-scorer", c_args, "scorer_c");
  ASSERT_TRUE(c.WaitForLog("coordinator", "scorer scorer-b joined", 1, 20)) << c.Log("coordinator");
  ASSERT_TRUE(c.WaitForLog("coordinator", "scorer scorer-c joined", 1, 20)) << c.Log("coordinator");

  // 1. Across the hosts, the same answer as align, both scorers taking part.
  const Finished first =
      c.Wait(c.StartIn(hosts.Name('d'), env, "mapalign", SubmitArgs(c, pair, 40), "submit1"), 60);
  ASSERT_EQ(first.exit_code, 0) << first.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(first.out), want);
  EXPECT_GE(Count(c.Log("scorer_b"), " in "), 1) << c.Log("scorer_b");
  EXPECT_GE(Count(c.Log("scorer_c"), " in "), 1) << c.Log("scorer_c");

  // 2. Host B's link goes down while it holds a batch of the next job: the job completes on C
  // with the same answer.
  const int b_before = Count(c.Log("scorer_b"), " in ");
  const pid_t submit =
      c.StartIn(hosts.Name('d'), env, "mapalign", SubmitArgs(c, pair, 40), "submit2");
  ASSERT_TRUE(c.WaitForLog("scorer_b", " in ", b_before + 1, 30)) << c.Log("coordinator");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // inside its next batch
  ASSERT_TRUE(hosts.Link('b', false));
  const Finished cut = c.Wait(submit, 60);
  ASSERT_EQ(cut.exit_code, 0) << cut.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(cut.out), want);
  EXPECT_GE(Count(c.Log("coordinator"), "scorer scorer-b lost: reassigning"), 1)
      << c.Log("coordinator");

  // 3. The link comes back: the coordinator sees scorer-b again and the next job uses it.
  ASSERT_TRUE(hosts.Link('b', true));
  ASSERT_TRUE(c.WaitForLog("coordinator", "scorer scorer-b joined", 2, 20)) << c.Log("coordinator");
  const int b_rejoined = Count(c.Log("scorer_b"), " in ");
  const Finished after =
      c.Wait(c.StartIn(hosts.Name('d'), env, "mapalign", SubmitArgs(c, pair, 40), "submit3"), 60);
  ASSERT_EQ(after.exit_code, 0) << after.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(after.out), want);
  EXPECT_GT(Count(c.Log("scorer_b"), " in "), b_rejoined) << c.Log("scorer_b");
  // `mapalign status` from the client's host lists both scorers.
  const Finished status =
      c.Wait(c.StartIn(hosts.Name('d'), env, "mapalign",
                       {"status", "--domain", std::to_string(c.domain())}, "status"),
             30);
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("scorer-b"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("scorer-c"), std::string::npos) << status.out;
}

// A network without multicast (the README's second set of commands): every host names the
// others in MAPALIGN_PEERS; processes on one host find each other through lan.xml's 127.0.0.1.
TEST(Hosts, UnicastPeersAloneDiscoverEveryHost) {
  Hosts hosts;
  if (!hosts.ok()) GTEST_SKIP() << "multi-host test skipped: " << hosts.why();
  ASSERT_TRUE(hosts.NoMulticast());
  Cluster c(74, "hosts_unicast");
  const auto pair = WritePair(c.dir(), 2);
  const std::string want = Align(c, pair);
  auto peers = [](const std::string& others) {
    std::string list;
    for (char h : others) list += (list.empty() ? "" : ",") + Hosts::Address(h);
    return LanEnv({"MAPALIGN_PEERS=" + list});
  };
  c.StartIn(hosts.Name('a'), peers("bcd"), "mapalign-coordinator", {}, "coordinator");
  c.StartIn(hosts.Name('a'), peers("bcd"), "mapalign-interpreter", {}, "interpreter");
  c.StartIn(hosts.Name('a'), peers("bcd"), "mapalign-hypothesizer", {}, "hypothesizer");
  c.StartIn(hosts.Name('b'), peers("acd"), "mapalign-scorer", {"--id", "scorer-b"}, "scorer_b");
  c.StartIn(hosts.Name('c'), peers("abd"), "mapalign-scorer", {"--id", "scorer-c"}, "scorer_c");
  ASSERT_TRUE(c.WaitForLog("coordinator", "scorer scorer-b joined", 1, 20)) << c.Log("coordinator");
  ASSERT_TRUE(c.WaitForLog("coordinator", "scorer scorer-c joined", 1, 20)) << c.Log("coordinator");
  const Finished got = c.Wait(
      c.StartIn(hosts.Name('d'), peers("abc"), "mapalign", SubmitArgs(c, pair, 40), "submit"), 60);
  ASSERT_EQ(got.exit_code, 0) << got.err << c.Log("coordinator");
  EXPECT_EQ(WithoutTimes(got.out), want);
}

}  // namespace
}  // namespace mapalign::testing
