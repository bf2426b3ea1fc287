#include "mapalign/journal.h"

namespace mapalign::coordinator {

void MemoryJournal::AddJob(const JournaledJob& job) {
  in_flight_[job.request.job_id] = {next_++, job};
}

void MemoryJournal::AddResult(const wire::Result& result) {
  const std::string& id = result.job_id;
  in_flight_.erase(id);
  if (finished_.count(id)) return;
  finished_[id] = result;
  finished_order_.push_back(id);
  if (finished_order_.size() > results_kept_) {
    finished_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
}

std::optional<std::string> MemoryJournal::ClientOf(const std::string& job_id) {
  if (auto it = in_flight_.find(job_id); it != in_flight_.end()) {
    return it->second.second.request.client;
  }
  if (auto it = finished_.find(job_id); it != finished_.end()) return it->second.client;
  return std::nullopt;
}

bool MemoryJournal::Finished(const std::string& job_id) { return finished_.count(job_id) > 0; }

std::vector<JournaledJob> MemoryJournal::InFlight() {
  std::map<uint64_t, const JournaledJob*> ordered;
  for (const auto& [id, entry] : in_flight_) ordered[entry.first] = &entry.second;
  std::vector<JournaledJob> out;
  for (const auto& [order, job] : ordered) out.push_back(*job);
  return out;
}

std::vector<wire::Result> MemoryJournal::LatestResults(size_t count) {
  std::vector<wire::Result> out;
  const size_t n = finished_order_.size();
  for (size_t i = n > count ? n - count : 0; i < n; ++i) {
    out.push_back(finished_.at(finished_order_[i]));
  }
  return out;
}

}  // namespace mapalign::coordinator
