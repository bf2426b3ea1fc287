// `mapalign launch`: the distributed pipeline on one machine in one command. Starts the
// interpreter, the hypothesizer, N scorers and the coordinator (binaries beside `mapalign`),
// restarts any that dies unexpectedly, and stops them all on Ctrl-C / SIGTERM. With
// --reference MAP or --pairwise it also runs the fleet node (mapalign-fleet).
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct LaunchFlags {
  std::string config;
  std::string journal;  // the coordinator's; "none": in memory
  std::string secure;   // DDS Security credentials: every node gets DIR/<its role>/
  int domain = 0;
  int scorers = 2;
  int capacity = 2;
  int scorer_threads = -1;  // -1: the scorer's config decides
  // The fleet (mapalign-fleet): standing goals instead of one-off jobs.
  std::string reference;
  bool pairwise = false;
  std::vector<std::string> fleet_args;  // --fleet-arg KEY=VALUE, passed as --KEY VALUE
};

struct Child {
  std::string name;  // for the log
  std::vector<std::string> argv;
  pid_t pid = -1;
  double started_ms = 0;
  int restarts = 0;
  double backoff_ms = 0;     // the wait before the next restart (doubles while it keeps dying)
  double restart_at_ms = 0;  // > 0: dead, to be restarted then
};

// A node that ran this long before dying is restarted at once (a kill, a crash in service);
// one that dies sooner waits kFirstBackoffMs, then twice as long each time it dies young
// again, up to kMaxBackoffMs (a crash loop: 17 restarts in 5 s before).
constexpr double kStableMs = 2000, kFirstBackoffMs = 250, kMaxBackoffMs = 10000;

std::string BinDir() {
  char buf[PATH_MAX] = {0};
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw Error(Error::Kind::kInternal, "cannot find the mapalign executable");
  std::string path(buf, static_cast<size_t>(n));
  return path.substr(0, path.rfind('/'));
}

pid_t Spawn(const Child& c) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error(Error::Kind::kInternal, std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Children die with the launcher, even when it is killed with SIGKILL.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    std::vector<char*> args;
    for (const auto& a : c.argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    std::fprintf(stderr, "mapalign: launch: cannot run %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  return pid;
}

int RunLaunch(LaunchFlags f) {
  using wire::Log;
  wire::SetProcessName("mapalign launch");
  if (f.journal.empty()) {
    // A restarted coordinator resumes its jobs from here (README "Recovery").
    const char* tmp = std::getenv("TMPDIR");
    f.journal = std::string(tmp && *tmp ? tmp : "/tmp") + "/mapalign-journal-" +
                std::to_string(getuid()) + "-domain" + std::to_string(f.domain) + ".sqlite";
  }
  const proto::AlignOptions options = LoadConfig(f.config, -1);  // fail now, not in children
  const std::string secure = f.secure.empty() ? options.security().dir() : f.secure;
  const std::string bin = BinDir();
  std::vector<Child> children;
  auto add = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    Child c;
    c.name = name;
    c.argv = {bin + "/" + exe, "--domain", std::to_string(f.domain)};
    if (!f.config.empty()) c.argv.insert(c.argv.end(), {"--config", f.config});
    if (!secure.empty()) {
      // Its own identity (DIR/<role>/), checked now: a missing file is one error here
      // instead of a node that exits 3 later.
      (void)wire::ResolveSecurity(secure, exe.substr(exe.find('-') + 1));
      c.argv.insert(c.argv.end(), {"--secure", secure});
    }
    c.argv.insert(c.argv.end(), extra.begin(), extra.end());
    if (access(c.argv[0].c_str(), X_OK) != 0) {
      throw Error(Error::Kind::kInput, c.argv[0] + ": not found beside mapalign (build it)");
    }
    children.push_back(std::move(c));
  };
  if (!f.reference.empty() || f.pairwise) {
    std::vector<std::string> args;
    if (!f.reference.empty()) args.insert(args.end(), {"--reference", f.reference});
    if (f.pairwise) args.insert(args.end(), {"--pairwise", "true"});
    for (const std::string& kv : f.fleet_args) {
      const size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw Error(Error::Kind::kUsage, "--fleet-arg takes KEY=VALUE, got '" + kv + "'");
      }
      args.insert(args.end(), {"--" + kv.substr(0, eq), kv.substr(eq + 1)});
    }
    add("fleet", "mapalign-fleet", args);
  }
  add("coordinator", "mapalign-coordinator",
      f.journal.empty() ? std::vector<std::string>{}
                        : std::vector<std::string>{"--journal", f.journal});
  add("interpreter", "mapalign-interpreter", {});
  add("hypothesizer", "mapalign-hypothesizer", {});
  for (int i = 0; i < f.scorers; ++i) {
    std::vector<std::string> args{"--capacity", std::to_string(f.capacity)};
    if (f.scorer_threads >= 0) {
      args.push_back("--threads");
      args.push_back(std::to_string(f.scorer_threads));
    }
    add("scorer " + std::to_string(i + 1), "mapalign-scorer", args);
  }
  wire::InstallStopHandler();
  for (Child& c : children) {
    c.pid = Spawn(c);
    c.started_ms = wire::NowMs();
    Log("started " + c.name + " (pid " + std::to_string(c.pid) + ")");
  }
  Log("pipeline running on domain " + std::to_string(f.domain) + " with " +
      std::to_string(f.scorers) + " scorers" +
      (secure.empty() ? std::string() : ", DDS Security with the credentials of " + secure) +
      "; Ctrl-C stops it");

  while (!wire::StopRequested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    int status = 0;
    pid_t pid;
    while ((pid = waitpid(-1, &status, WNOHANG)) > 0) {
      for (Child& c : children) {
        if (c.pid != pid) continue;
        const std::string how = WIFSIGNALED(status)
                                    ? "killed by signal " + std::to_string(WTERMSIG(status))
                                    : "exited with " + std::to_string(WEXITSTATUS(status));
        c.pid = -1;
        if (wire::StopRequested()) break;
        // A node that exits 2 (usage) or 3 (its configuration, its DDS configuration, its
        // journal: RunNode's codes) would only fail again: restarting it forever hid the error.
        if (WIFEXITED(status) && (WEXITSTATUS(status) == 2 || WEXITSTATUS(status) == 3)) {
          Log(c.name + " " + how + " (usage or configuration error, see its log): not restarting");
          continue;
        }
        const double now = wire::NowMs();
        c.backoff_ms = now - c.started_ms >= kStableMs
                           ? 0
                           : std::clamp(2 * c.backoff_ms, kFirstBackoffMs, kMaxBackoffMs);
        c.restart_at_ms = now + c.backoff_ms;
        Log(c.name + " (pid " + std::to_string(pid) + ") " + how + ": restarting in " +
            std::to_string(static_cast<int>(c.backoff_ms)) + " ms");
      }
    }
    for (Child& c : children) {
      if (c.restart_at_ms <= 0 || wire::NowMs() < c.restart_at_ms || wire::StopRequested()) {
        continue;
      }
      c.restart_at_ms = 0;
      c.pid = Spawn(c);
      c.started_ms = wire::NowMs();
      ++c.restarts;
      Log("restarted " + c.name + " (pid " + std::to_string(c.pid) + ", restart " +
          std::to_string(c.restarts) + ")");
    }
  }

  Log("stopping the pipeline");
  for (const Child& c : children) {
    if (c.pid > 0) kill(c.pid, SIGTERM);
  }
  const double deadline = wire::NowMs() + 5000;
  size_t running = children.size();
  while (running > 0) {
    running = 0;
    for (Child& c : children) {
      if (c.pid <= 0) continue;
      if (waitpid(c.pid, nullptr, WNOHANG) == c.pid) {
        c.pid = -1;
      } else {
        ++running;
      }
    }
    if (running == 0) break;
    if (wire::NowMs() > deadline) {
      for (Child& c : children) {
        if (c.pid <= 0) continue;
        Log(c.name + " did not stop within 5 s: killing it");
        kill(c.pid, SIGKILL);
        waitpid(c.pid, nullptr, 0);
        c.pid = -1;
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Log("stopped");
  return kExitOk;
}

Runner SetupLaunch(CLI::App* cmd) {
  auto f = std::make_shared<LaunchFlags>();
  cmd->add_option("--scorers", f->scorers, "how many scorers to run")->check(CLI::Range(0, 64));
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--config", f->config, "text-format options given to every node");
  cmd->add_option("--journal", f->journal,
                  "the coordinator's SQLite journal (default: $TMPDIR/mapalign-journal-<uid>-"
                  "domain<N>.sqlite; \"none\": in memory)");
  cmd->add_option("--secure", f->secure,
                  "DDS Security: the credentials directory (configs/secure/make-test-"
                  "credentials.sh); each node uses DIR/<its role>/. Default: the config's "
                  "security.dir, else off");
  cmd->add_option("--reference", f->reference,
                  "also run the fleet: keep every robot's latest map aligned to this map");
  cmd->add_flag("--pairwise", f->pairwise,
                "also run the fleet: align robots to each other and place them in one frame");
  cmd->add_option("--fleet-arg", f->fleet_args,
                  "KEY=VALUE for mapalign-fleet (min-interval, min-change, max-in-flight, "
                  "job-timeout, lost-factor, confirm-below, confirm-after, merge-period, pattern, "
                  "merged-topic)");
  cmd->add_option("--capacity", f->capacity, "batches each scorer takes at once")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--scorer-threads", f->scorer_threads,
                  "threads of each scorer (0 = all cores; default: its config's scorer.threads)")
      ->check(CLI::Range(0, 256));
  return [f] { return RunLaunch(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(launch, "run the whole DDS pipeline locally until Ctrl-C",
                             SetupLaunch);

}  // namespace mapalign::cli
