#include "cluster.h"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "floor_plan.h"
#include "scratch_dir.h"

namespace mapalign::testing {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

namespace {
int DomainOffset() {
  const char* offset = std::getenv("MAPALIGN_TEST_DOMAIN_OFFSET");
  return offset && *offset ? std::atoi(offset) : 0;
}
}  // namespace

Cluster::Cluster(int domain, const std::string& name) : domain_(domain + DomainOffset()) {
  // Removed when the test ends (kept with the nodes' logs if it failed); the nodes' own temp
  // files (a default journal: $TMPDIR/mapalign-journal-*) go into it too, see StartIn.
  dir_ = ScratchDir("pipeline_" + name);
  // Every process of the test (and the test itself, for injection) on loopback only.
  setenv("CYCLONEDDS_URI", "file://" MAPALIGN_SOURCE_DIR "/configs/cyclonedds/loopback.xml", 1);
}

Cluster::~Cluster() {
  for (pid_t pid : pids_) kill(pid, SIGTERM);
  const double deadline = Now() + 5;
  for (pid_t pid : pids_) {
    while (waitpid(pid, nullptr, WNOHANG) == 0) {
      if (Now() > deadline) {
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

pid_t Cluster::Start(const std::string& exe, const std::vector<std::string>& args,
                     const std::string& log) {
  return StartIn("", {}, exe, args, log);
}

pid_t Cluster::StartIn(const std::string& netns, const std::vector<std::string>& env,
                       const std::string& exe, const std::vector<std::string>& args,
                       const std::string& log) {
  std::vector<std::string> argv{std::string(MAPALIGN_BIN_DIR) + "/" + exe};
  if (exe != "mapalign") argv.insert(argv.end(), {"--domain", std::to_string(domain_)});
  argv.insert(argv.end(), args.begin(), args.end());
  const std::string err_path = dir_ + "/" + log + ".log";
  const std::string out_path = dir_ + "/" + log + ".out";
  const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND, 0644);
  const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (err < 0 || out < 0) throw std::runtime_error("cannot create " + err_path);
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  // The environment, with `env` replacing variables of the same name; TMPDIR is the
  // cluster's directory unless `env` says otherwise.
  std::vector<std::string> overrides = env;
  if (std::none_of(env.begin(), env.end(),
                   [](const std::string& v) { return v.rfind("TMPDIR=", 0) == 0; })) {
    overrides.push_back("TMPDIR=" + dir_);
  }
  std::vector<std::string> environment;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const std::string& v : overrides) {
      replaced = replaced || entry.compare(0, v.find('=') + 1, v, 0, v.find('=') + 1) == 0;
    }
    if (!replaced) environment.push_back(entry);
  }
  environment.insert(environment.end(), overrides.begin(), overrides.end());
  std::vector<char*> cenv;
  for (auto& e : environment) cenv.push_back(const_cast<char*>(e.c_str()));
  cenv.push_back(nullptr);
  int ns = -1;
  if (!netns.empty()) {
    ns = open(("/var/run/netns/" + netns).c_str(), O_RDONLY | O_CLOEXEC);
    if (ns < 0) throw std::runtime_error("no network namespace " + netns);
  }
  const pid_t pid = fork();
  if (pid == 0) {
    if (ns >= 0 && setns(ns, CLONE_NEWNET) != 0) _exit(126);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    execve(cargv[0], cargv.data(), cenv.data());
    _exit(127);
  }
  if (ns >= 0) close(ns);
  close(err);
  close(out);
  if (pid < 0) throw std::runtime_error("fork failed");
  pids_.push_back(pid);
  logs_.emplace_back(pid, log);
  return pid;
}

void Cluster::StartPipeline(int scorers, const std::vector<std::string>& scorer_args) {
  Start("mapalign-coordinator", {}, "coordinator");
  Start("mapalign-interpreter", {}, "interpreter");
  Start("mapalign-hypothesizer", {}, "hypothesizer");
  for (int i = 0; i < scorers; ++i) {
    Start("mapalign-scorer", scorer_args, "scorer" + std::to_string(i + 1));
  }
}

pid_t Cluster::StartCli(const std::vector<std::string>& args, const std::string& log) {
  return Start("mapalign", args, log);
}

Finished Cluster::Wait(pid_t pid, double timeout_s) {
  Finished f;
  const double deadline = Now() + timeout_s * MAPALIGN_TEST_TIMEOUT_SCALE;
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (Now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      status = -1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  f.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  for (auto& [p, log] : logs_) {
    if (p != pid) continue;
    f.out = Slurp(dir_ + "/" + log + ".out");
    f.err = Slurp(dir_ + "/" + log + ".log");
  }
  return f;
}

Finished Cluster::RunCli(const std::vector<std::string>& args, double timeout_s) {
  return Wait(StartCli(args, "cli" + std::to_string(++counter_)), timeout_s);
}

bool Cluster::Alive(pid_t pid) { return waitpid(pid, nullptr, WNOHANG) == 0; }

void Cluster::Kill(pid_t pid, int signal) {
  kill(pid, signal);
  if (signal == SIGKILL) waitpid(pid, nullptr, 0);
}

std::string Cluster::Log(const std::string& log) const { return Slurp(dir_ + "/" + log + ".log"); }

bool Cluster::WaitForLog(const std::string& log, const std::string& text, int count,
                         double timeout_s) const {
  const double deadline = Now() + timeout_s * MAPALIGN_TEST_TIMEOUT_SCALE;
  while (Count(Log(log), text) < count) {
    if (Now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int Count(const std::string& haystack, const std::string& text) {
  int n = 0;
  for (size_t at = haystack.find(text); at != std::string::npos; at = haystack.find(text, at + 1)) {
    ++n;
  }
  return n;
}

std::string WithoutTimes(const std::string& json) {
  const size_t at = json.find("\"times_ms\":{");
  if (at == std::string::npos) return json;
  const size_t end = json.find('}', at);
  return json.substr(0, at) + json.substr(end + 1);
}

std::pair<std::string, std::string> WritePair(const std::string& dir, int k) {
  const MapImage dst = Draw(OfficePlan());
  Distortion d;
  d.similarity = {0.8 + 0.1 * (k % 4), 10.0 + 17.0 * k, 150.0 + 10 * k, -20.0 + 5 * k};
  d.width = 800;
  d.height = 700;
  d.noise_fraction = 0.002;
  d.seed = static_cast<unsigned>(3 + k);
  const MapImage src = Distort(dst, d);
  const std::string s = dir + "/src_" + std::to_string(k) + ".png";
  const std::string t = dir + "/dst_" + std::to_string(k) + ".png";
  WritePng(src, s);
  WritePng(dst, t);
  return {s, t};
}

}  // namespace mapalign::testing
