// What every pipeline process shares: logging, stop signals, command-line parsing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign::wire {

// One line on stderr: "<time> <process>: <message>".
void SetProcessName(const std::string& name);
void Log(const std::string& message);

// Cyclone DDS's own log lines go through Log, at most 10 per 10 s (then a count of the lines
// left out). RunNode does this for every node.
void RouteDdsLog();

// A thread that gives the heap's free memory back to the system (malloc_trim) once the
// process has been idle for 5 s. RunNode starts it for every node.
void ReleaseMemoryWhenIdle();
// Also while busy: once the heap's free memory still resident has grown by `bytes` (it checks
// every second), it goes back to the system. For the nodes whose large blocks are samples of
// every size (arrangements, batches): kept in the heap (ReuseFreedMemory), their freed blocks
// left holes that the next ones did not fit, and a busy node's heap grew for minutes, never
// idle long enough to be trimmed. Not for nodes whose work is big images (the interpreter, the
// fleet), where faulting fresh pages in costs more than the work. 0 (the default): off.
// Above 0 it also puts every thread of the process on one heap (M_ARENA_MAX 1) and gives
// blocks of 16 kB and more a mapping of their own, so that freed blocks leave fewer holes:
// call it first in the node's Run, before DDS starts its threads.
void ReleaseFreedMemoryBeyond(size_t bytes);
// What the coordinator, hypothesizer and scorers pass: 1 MB, a few percent of what they hold.
inline constexpr size_t kFreedMemoryKept = size_t{1} << 20;

// SIGINT/SIGTERM set a flag instead of killing the process.
void InstallStopHandler();
bool StopRequested();

// Milliseconds on a monotonic clock.
double NowMs();
// Milliseconds since the epoch (the wall clock): for times that must survive a restart.
double WallMs();

// "--key value" pairs and bare "--flag"s. Throws Error(kUsage) for anything else or an
// unknown key (`known` lists keys taking a value; flags are keys mapped to "" in `flags`).
struct Args {
  std::map<std::string, std::string> values;
  std::vector<std::string> positional;
  std::string Get(const std::string& key, const std::string& fallback) const;
  int GetInt(const std::string& key, int fallback) const;
};
Args ParseArgs(const std::vector<std::string>& argv, const std::vector<std::string>& known,
               bool allow_positional);

// The options of a node: --config FILE (text format over the defaults) or the defaults.
proto::AlignOptions NodeOptions(const Args& args);

// The body of a node main(): runs `body`, turns Error into a log line and exit code 2/3.
// Every node also takes --secure DIR (DDS Security, security.h; default: the config's
// security.dir) with the role named by `name` without "mapalign-".
int RunNode(const std::string& name, int argc, char** argv, int (*body)(const Args&),
            std::vector<std::string> known_keys);

}  // namespace mapalign::wire
