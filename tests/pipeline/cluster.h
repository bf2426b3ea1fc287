// Test helpers for the distributed pipeline: node processes on one DDS domain, the `mapalign`
// CLI run to completion, and log inspection.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace mapalign::testing {

struct Finished {
  int exit_code = -1;  // -1: killed by a signal or timed out
  std::string out;
  std::string err;
};

// The processes of one test, all on `domain` with the loopback configuration; every process
// still running is stopped (SIGTERM, then SIGKILL) when the cluster goes. The environment
// variable MAPALIGN_TEST_DOMAIN_OFFSET (default 0) is added to `domain`, so that two checkouts
// can run their suites side by side on one machine without hearing each other.
class Cluster {
 public:
  Cluster(int domain, const std::string& name);
  ~Cluster();
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  int domain() const { return domain_; }
  const std::string& dir() const { return dir_; }

  // Starts build/bin/<exe> --domain N <args>; its stderr goes to dir/<log>.log.
  pid_t Start(const std::string& exe, const std::vector<std::string>& args, const std::string& log);
  // The same inside the network namespace `netns` (/var/run/netns/NAME, `ip netns add`), with
  // `env` ("NAME=value") added to the environment.
  pid_t StartIn(const std::string& netns, const std::vector<std::string>& env,
                const std::string& exe, const std::vector<std::string>& args,
                const std::string& log);
  // The usual four: interpreter, hypothesizer, coordinator and `scorers` scorers (extra args).
  void StartPipeline(int scorers, const std::vector<std::string>& scorer_args = {});
  // Runs build/bin/mapalign <args> (in the background until Wait).
  pid_t StartCli(const std::vector<std::string>& args, const std::string& log);
  // Timeouts here and in WaitForLog are scaled by MAPALIGN_TEST_TIMEOUT_SCALE
  // (tests/CMakeLists.txt).
  Finished Wait(pid_t pid, double timeout_s);
  Finished RunCli(const std::vector<std::string>& args, double timeout_s = 60);
  bool Alive(pid_t pid);
  void Kill(pid_t pid, int signal);
  std::string Log(const std::string& log) const;
  // Waits until dir/<log>.log contains `text` `count` times; false on timeout.
  bool WaitForLog(const std::string& log, const std::string& text, int count,
                  double timeout_s) const;

 private:
  int domain_;
  std::string dir_;
  std::vector<pid_t> pids_;
  std::vector<std::pair<pid_t, std::string>> logs_;
  int counter_ = 0;
};

// Occurrences of `text` in `haystack`.
int Count(const std::string& haystack, const std::string& text);
// A result JSON without its "times_ms" object (wall times differ from run to run).
std::string WithoutTimes(const std::string& json);
// Writes a synthetic pair (floor_plan.h) under `dir`: dir/src_<k>.png, dir/dst_<k>.png, with a
// distortion that varies with k. Returns {src, dst}.
std::pair<std::string, std::string> WritePair(const std::string& dir, int k);

}  // namespace mapalign::testing
