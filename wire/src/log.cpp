#include <dds/ddsrt/log.h>
#include <malloc.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"

namespace mapalign::wire {
namespace {
std::string& ProcessName() {
  static std::string name = "mapalign";
  return name;
}
std::mutex log_mutex;

// What --help says a node option defaults to ("<node>:<key>" first, then "<key>").
std::string DefaultOf(const std::string& node, const std::string& key) {
  static const std::map<std::string, std::string> defaults{
      {"config", "the defaults of configs/default.textproto"},
      {"domain", "0"},
      {"mapalign-interpreter:threads", "2"},
      {"mapalign-scorer:threads", "the config's scorer.threads, 0 = all cores"},
      {"capacity", "2"},
      {"id", "<host>:<pid>"},
      {"delay-ms", "0"},
      {"reference", "none"},
      {"pattern", "rt/*/map"},
      {"merged-topic", "rt/map_merged"},
      {"min-interval", "2"},
      {"min-change", "0.002"},
      {"job-timeout", "30"},
      {"max-in-flight", "4"},
      {"lost-factor", "4"},
      {"confirm-below", "0.99"},
      {"confirm-after", "15"},
      {"merge-period", "2"},
      {"pairwise", "false"},
      {"secure", "off (the config's security.dir); DIR: credentials, DIR/<role>/ used"},
  };
  auto it = defaults.find(node + ":" + key);
  if (it == defaults.end()) it = defaults.find(key);
  return it == defaults.end() ? "" : it->second;
}
volatile sig_atomic_t stop_flag = 0;
void OnStop(int) { stop_flag = 1; }
}  // namespace

void SetProcessName(const std::string& name) { ProcessName() = name; }

namespace {
// Cyclone's own warnings and errors, through our log and rate-limited: a 3 s link outage made
// a scorer write 494 lines. At most kDdsLinesPerWindow lines per window, then one line with
// how many were left out.
constexpr int kDdsLinesPerWindow = 10;
constexpr double kDdsWindowMs = 10000;
std::mutex dds_log_mutex;
double dds_window_start = -1e300;
int dds_lines_in_window = 0;
uint64_t dds_suppressed = 0, dds_suppressed_total = 0;

void DdsLogSink(void*, const dds_log_data_t* data) {
  std::string text(data->message ? data->message : "", data->message ? data->size : 0);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const char* level = (data->priority & DDS_LC_FATAL)     ? "fatal"
                      : (data->priority & DDS_LC_ERROR)   ? "error"
                      : (data->priority & DDS_LC_WARNING) ? "warning"
                                                          : "info";
  std::string summary;
  {
    std::lock_guard<std::mutex> lock(dds_log_mutex);
    const double now = NowMs();
    if (now - dds_window_start > kDdsWindowMs) {
      if (dds_suppressed > 0) {
        summary = "Cyclone DDS: " + std::to_string(dds_suppressed) + " more lines left out (" +
                  std::to_string(dds_suppressed_total) + " in all)";
      }
      dds_window_start = now;
      dds_lines_in_window = 0;
      dds_suppressed = 0;
    }
    if (dds_lines_in_window >= kDdsLinesPerWindow) {
      ++dds_suppressed;
      ++dds_suppressed_total;
      text.clear();
    } else {
      ++dds_lines_in_window;
    }
  }
  if (!summary.empty()) Log(summary);
  if (!text.empty()) Log(std::string("Cyclone DDS ") + level + ": " + text);
}
}  // namespace

void RouteDdsLog() { dds_set_log_sink(DdsLogSink, nullptr); }

namespace {
double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double RssMb() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

// What the process holds beyond the heap's blocks in use: its code, stacks and DDS buffers,
// and the heap's free memory still resident (what malloc_trim gives back).
double ResidentBeyondInUseMb() {
#ifdef __GLIBC__
  const struct mallinfo2 m = mallinfo2();
  return RssMb() - static_cast<double>(m.uordblks + m.hblkhd) / (1 << 20);
#else
  return 0;
#endif
}

std::atomic<size_t> free_cap_bytes{0};
}  // namespace

void ReleaseFreedMemoryBeyond(size_t bytes) {
#ifdef __GLIBC__
  if (bytes > 0) {
    // What keeps such a node's heap growing with its blocks in use flat is holes: freed blocks
    // between live ones, in pages malloc_trim cannot give back (16-robot fleet, coordinator
    // with one arena, minute 1 -> 5: in use 9.9 -> 9.8 MB, the heap 10.6 -> 13.4 MB, and a
    // malloc_trim called by hand at minute 2.5 returned nothing). Two sources of them go:
    // - blocks of kMmapFrom and more (samples, a job's hypotheses and scores) are mapped and
    //   unmapped on their own, so a burst of them no longer extends the heap for small
    //   long-lived blocks to settle in (same run: the heap 7.8 -> 8.9 MB, 2.6 -> 3.0 MB
    //   mapped; a map and its page faults cost microseconds, a job 100 ms);
    // - every thread allocates from the one heap: glibc gives each new thread (Cyclone's
    //   receive and event threads, the scorers' per-batch workers) an arena of its own, whose
    //   free top malloc_trim leaves resident. Only threads that allocate after this join it:
    //   the nodes call this before they start DDS, and the idle thread sleeps first.
    constexpr int kMmapFrom = 16 << 10;
    mallopt(M_MMAP_THRESHOLD, kMmapFrom);
    mallopt(M_ARENA_MAX, 1);
  }
#endif
  free_cap_bytes = bytes;
}

void ReleaseMemoryWhenIdle() {
  // The nodes keep freed memory in the heap while they work (ReuseFreedMemory: faulting fresh
  // pages in cost more than the work); once a node has been idle (under 1 % of a core for
  // kIdleSeconds) the heap's free memory goes back to the system, once per idle spell.
  constexpr double kIdleSeconds = 5, kIdleCpu = 0.01;
  std::thread([] {
    // Nothing allocated before the first sleep: the node's ReleaseFreedMemoryBeyond, which
    // limits the heap to one arena, comes first (a thread's first allocation picks its arena).
    std::this_thread::sleep_for(std::chrono::seconds(1));
    double last_cpu = CpuSeconds(), idle_for = 0;
    bool trimmed = true;
    // The least resident memory beyond the blocks in use since the last trim: what it grew by
    // since is freed memory kept resident.
    double beyond_low = ResidentBeyondInUseMb();
    for (;;) {
      std::this_thread::sleep_for(std::chrono::seconds(1));
      if (const size_t cap = free_cap_bytes; cap > 0) {
        const double beyond = ResidentBeyondInUseMb();
        beyond_low = std::min(beyond_low, beyond);
        if (beyond - beyond_low > static_cast<double>(cap) / (1 << 20)) {
          malloc_trim(0);
          beyond_low = ResidentBeyondInUseMb();
        }
      }
      const double cpu = CpuSeconds();
      const bool idle = cpu - last_cpu < kIdleCpu;
      last_cpu = cpu;
      if (!idle) {
        idle_for = 0;
        trimmed = false;
        continue;
      }
      idle_for += 1;
      if (trimmed || idle_for < kIdleSeconds) continue;
      const double before = RssMb();
      malloc_trim(0);
      trimmed = true;
      const double after = RssMb();
      if (before - after >= 1) {
        char line[96];
        std::snprintf(line, sizeof line, "idle: returned %.1f MB to the system (RSS %.1f MB)",
                      before - after, after);
        Log(line);
      }
    }
  }).detach();
}

void Log(const std::string& message) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = static_cast<int>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  // One write per line, so that lines of processes sharing a terminal do not interleave.
  const std::string line = std::string(stamp) + ' ' + ProcessName() + '[' +
                           std::to_string(getpid()) + "]: " + message + '\n';
  std::lock_guard<std::mutex> lock(log_mutex);
  (void)!write(STDERR_FILENO, line.data(), line.size());
}

void InstallStopHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return stop_flag != 0; }

double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double WallMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string Args::Get(const std::string& key, const std::string& fallback) const {
  auto it = values.find(key);
  return it == values.end() ? fallback : it->second;
}

int Args::GetInt(const std::string& key, int fallback) const {
  auto it = values.find(key);
  if (it == values.end()) return fallback;
  try {
    size_t used = 0;
    const int v = std::stoi(it->second, &used);
    if (used == it->second.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error(Error::Kind::kUsage, "--" + key + " needs an integer, got '" + it->second + "'");
}

Args ParseArgs(const std::vector<std::string>& argv, const std::vector<std::string>& known,
               bool allow_positional) {
  Args args;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) == 0) {
      const std::string key = a.substr(2);
      bool ok = false;
      for (const auto& k : known) ok = ok || k == key;
      if (!ok) throw Error(Error::Kind::kUsage, "unknown option " + a);
      if (i + 1 >= argv.size()) throw Error(Error::Kind::kUsage, a + " needs a value");
      args.values[key] = argv[++i];
    } else if (allow_positional) {
      args.positional.push_back(a);
    } else {
      throw Error(Error::Kind::kUsage, "unexpected argument '" + a + "'");
    }
  }
  return args;
}

proto::AlignOptions NodeOptions(const Args& args) {
  const std::string path = args.Get("config", "");
  return path.empty() ? DefaultOptions() : LoadOptions(path);
}

int RunNode(const std::string& name, int argc, char** argv, int (*body)(const Args&),
            std::vector<std::string> known_keys) {
  // Every node takes --secure DIR: its role is its kind (mapalign-scorer: scorer).
  known_keys.push_back("secure");
  SetProcessName(name);
  RouteDdsLog();
  ReuseFreedMemory();  // nodes handle map after map
  ReleaseMemoryWhenIdle();
  try {
    std::vector<std::string> v(argv + 1, argv + argc);
    for (const auto& a : v) {
      if (a == "--help" || a == "-h") {
        std::cout << "usage: " << name;
        for (const auto& k : known_keys) std::cout << " [--" << k << " VALUE]";
        std::cout << "\n";
        for (const auto& k : known_keys) {
          const std::string d = DefaultOf(name, k);
          std::cout << "  --" << k << (d.empty() ? "" : "  (default: " + d + ")") << "\n";
        }
        return 0;
      }
    }
    const Args args = ParseArgs(v, known_keys, false);
    const std::string role = name.rfind("mapalign-", 0) == 0 ? name.substr(9) : name;
    EnableSecurity(args.Get("secure", NodeOptions(args).security().dir()), role);
    if (ActiveSecurity()) Log("DDS Security on: identity " + ActiveSecurity()->dir);
    InstallStopHandler();
    return body(args);
  } catch (const Error& e) {
    Log(std::string("error: ") + e.what());
    // 2 and 3 (usage, configuration or input: the node's --config, its DDS configuration,
    // its journal) would only fail again: `launch` does not restart them. A failure while
    // running (kInternal: a write that timed out) is 4, and restarted.
    if (e.kind() == Error::Kind::kUsage) return 2;
    return e.kind() == Error::Kind::kInternal ? 4 : 3;
  } catch (const std::exception& e) {
    Log(std::string("internal error: ") + e.what());
    return 4;
  }
}

}  // namespace mapalign::wire
