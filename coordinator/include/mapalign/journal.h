// The coordinator's journal: every job it accepted and every result it published, kept where
// a restarted coordinator finds them. JobTable writes a result here before it is published
// (so a published result is always journaled, and final), resumes the jobs still in flight
// after a restart (with their absolute deadlines), and republishes the latest results.
// Plain messages only: JobTable stays DDS-free; MemoryJournal is the fake for tests (and what
// a coordinator without a journal file uses), OpenSqliteJournal the real one.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mapalign/wire/messages.h"

namespace mapalign::coordinator {

// A job accepted: its request and when it started and must be over, in the table's clock (the
// node's is the wall clock, milliseconds since the epoch, so the times survive a restart).
struct JournaledJob {
  wire::Request request;
  double start_ms = 0;
  double deadline_ms = 0;
};

class Journal {
 public:
  virtual ~Journal() = default;
  // A job accepted (its id not seen before).
  virtual void AddJob(const JournaledJob& job) = 0;
  // A job's final result (or a request's error): the job is no longer in flight.
  virtual void AddResult(const wire::Result& result) = 0;
  // The client of the job with this id, in flight or finished; nullopt when it is unknown.
  virtual std::optional<std::string> ClientOf(const std::string& job_id) = 0;
  // Whether the job with this id has its result.
  virtual bool Finished(const std::string& job_id) = 0;
  // The jobs accepted that have no result, in the order they were accepted.
  virtual std::vector<JournaledJob> InFlight() = 0;
  // The last `count` results, oldest first.
  virtual std::vector<wire::Result> LatestResults(size_t count) = 0;
};

// In memory, the last `results_kept` finished jobs remembered (bounded: what a coordinator
// without a journal file knew before).
class MemoryJournal : public Journal {
 public:
  explicit MemoryJournal(size_t results_kept = 4096) : results_kept_(results_kept) {}
  void AddJob(const JournaledJob& job) override;
  void AddResult(const wire::Result& result) override;
  std::optional<std::string> ClientOf(const std::string& job_id) override;
  bool Finished(const std::string& job_id) override;
  std::vector<JournaledJob> InFlight() override;
  std::vector<wire::Result> LatestResults(size_t count) override;

 private:
  size_t results_kept_;
  uint64_t next_ = 0;
  std::map<std::string, std::pair<uint64_t, JournaledJob>> in_flight_;  // by id: order, job
  std::map<std::string, wire::Result> finished_;
  std::deque<std::string> finished_order_;
};

// A SQLite database at `path` (created if missing; WAL mode: a commit survives the process
// being killed). Throws Error(kInput) naming the path when it cannot be opened or is not a
// journal. `results_kept` bounds the results table (the oldest are deleted).
std::unique_ptr<Journal> OpenSqliteJournal(const std::string& path, size_t results_kept = 1000000);

}  // namespace mapalign::coordinator
