// What every pipeline node tells `mapalign status`: one NodeStatus sample on mapalign/status
// (idl/mapalign.idl), keyed by node, written every second. Every node kind runs one
// StatusPublisher; its main only feeds it numbers (capacity, load, jobs in flight, results),
// the drop counters come from Drop() (convert.h), and a background thread writes the sample,
// so a node busy with one long task keeps reporting. The writer's AUTOMATIC liveliness lease
// (kStatusLeaseMs) makes a killed node disappear from every reader within about that long; a
// node that stops cleanly disappears at once.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "mapalign/options.h"
#include "mapalign/wire/dds.h"
#include "mapalign/wire/messages.h"

namespace mapalign::wire {

// mapalign's version (the CMake project's), e.g. "0.1".
std::string Version();
// This machine's host name ("unknown" if it has none).
std::string HostName();
// FNV-1a 64 of the options in text format (OptionsToText): equal configs, equal hashes.
uint64_t OptionsHash(const proto::AlignOptions& options);

inline constexpr int64_t kStatusPeriodMs = 1000;
// At most this many of the oldest jobs in flight are listed with their age.
inline constexpr size_t kStatusJobsListed = 8;

class StatusPublisher {
 public:
  // `kind`: "interpreter", "hypothesizer", "scorer", "coordinator" or "fleet". `node_id`
  // defaults to "<kind>@<host>:<pid>" (scorers pass their scorer id). Writes the first
  // sample at once.
  StatusPublisher(const Participant& participant, const std::string& kind,
                  const proto::AlignOptions& options, const std::string& node_id = "");
  ~StatusPublisher();
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  const std::string& node_id() const { return node_id_; }
  // Batches (scorer) or maps (interpreter) handled at once, and how many are in use now.
  void SetCapacity(uint32_t capacity);
  void SetLoad(uint32_t load);
  // The jobs in flight: how many, and the start time (NowMs) of each of the oldest few
  // (any order; the oldest kStatusJobsListed are kept).
  void SetJobs(size_t count, std::vector<std::pair<std::string, double>> start_ms);
  // Counts what the node produced (a result, an arrangement, a scored batch, a placement...).
  void CountResults(uint64_t n = 1);
  // The record the next sample carries (for tests).
  NodeStatusRecord Snapshot();

 private:
  void Run();
  void WriteNow();

  std::string node_id_;
  double start_ms_ = 0;
  Topic topic_;
  Writer writer_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  NodeStatusRecord record_;
  std::vector<std::pair<std::string, double>> job_starts_;
  std::deque<double> result_times_ms_;  // of the last minute
  std::thread thread_;
};

}  // namespace mapalign::wire
