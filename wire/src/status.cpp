#include "mapalign/wire/status.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"

#ifndef MAPALIGN_VERSION
#define MAPALIGN_VERSION "unknown"
#endif

namespace mapalign::wire {

std::string Version() { return MAPALIGN_VERSION; }

std::string HostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "unknown";
  return buf;
}

uint64_t OptionsHash(const proto::AlignOptions& options) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : OptionsToText(options)) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

StatusPublisher::StatusPublisher(const Participant& participant, const std::string& kind,
                                 const proto::AlignOptions& options, const std::string& node_id)
    : start_ms_(NowMs()),
      topic_(participant, &mapalign_wire_NodeStatus_desc, kStatusTopic),
      writer_(topic_) {
  record_.kind = kind;
  record_.host = HostName();
  record_.pid = static_cast<int32_t>(getpid());
  record_.node_id =
      node_id.empty() ? kind + "@" + record_.host + ":" + std::to_string(record_.pid) : node_id;
  record_.version = Version();
  record_.config_hash = OptionsHash(options);
  node_id_ = record_.node_id;
  WriteNow();
  thread_ = std::thread([this] { Run(); });
}

StatusPublisher::~StatusPublisher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  // The writer goes with this object: readers see the node leave at once.
}

void StatusPublisher::SetCapacity(uint32_t capacity) {
  std::lock_guard<std::mutex> lock(mutex_);
  record_.capacity = capacity;
}

void StatusPublisher::SetLoad(uint32_t load) {
  std::lock_guard<std::mutex> lock(mutex_);
  record_.load = load;
}

void StatusPublisher::SetJobs(size_t count, std::vector<std::pair<std::string, double>> start_ms) {
  const size_t keep = std::min(start_ms.size(), kStatusJobsListed);
  std::partial_sort(start_ms.begin(), start_ms.begin() + keep, start_ms.end(),
                    [](const auto& a, const auto& b) { return a.second < b.second; });
  start_ms.resize(keep);
  std::lock_guard<std::mutex> lock(mutex_);
  record_.jobs_in_flight = static_cast<uint32_t>(count);
  job_starts_ = std::move(start_ms);
}

void StatusPublisher::CountResults(uint64_t n) {
  const double now = NowMs();
  std::lock_guard<std::mutex> lock(mutex_);
  record_.results_total += n;
  for (uint64_t i = 0; i < n && i < 100000; ++i) result_times_ms_.push_back(now);
}

NodeStatusRecord StatusPublisher::Snapshot() {
  const double now = NowMs();
  std::vector<DropCounter> drops = DropCounters();
  std::lock_guard<std::mutex> lock(mutex_);
  while (!result_times_ms_.empty() && now - result_times_ms_.front() > 60000) {
    result_times_ms_.pop_front();
  }
  NodeStatusRecord r = record_;
  r.uptime_s = (now - start_ms_) / 1000;
  r.results_per_min = static_cast<double>(result_times_ms_.size());
  r.oldest_jobs.clear();
  for (const auto& [job, start] : job_starts_)
    r.oldest_jobs.emplace_back(job, (now - start) / 1000);
  r.drops = std::move(drops);
  return r;
}

void StatusPublisher::WriteNow() {
  try {
    NodeStatusOut out(Snapshot());
    writer_.Write(out.sample());
  } catch (const std::exception& e) {
    Log(std::string("status not published: ") + e.what());  // never takes the node down
  }
}

void StatusPublisher::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(kStatusPeriodMs));
    if (stop_) break;
    lock.unlock();
    WriteNow();
    lock.lock();
  }
}

}  // namespace mapalign::wire
