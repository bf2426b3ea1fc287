// The plain C++ form of the pipeline's messages (no DDS in here): what convert.h turns the
// wire samples into and back, and what DDS-free stage logic (coordinator::JobTable) takes and
// returns, so that logic is testable without processes.
#pragma once

#include <cstdint>
#include <deque>
#include <list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace mapalign::wire {

// A map version: FNV-1a 64 of the size and pixels (same content -> same version).
uint64_t ContentVersion(const MapImage& map);
// The interpreter-options part of an arrangement's key: FNV-1a 64 of their text format.
uint64_t InterpreterConfigVersion(const proto::InterpreterOptions& options);

// What names one arrangement: the map version and the interpreter options it was made with.
struct ArrangementKey {
  std::string map_id;
  uint64_t version = 0;
  uint64_t interpreter_config = 0;
  bool operator<(const ArrangementKey& o) const {
    if (map_id != o.map_id) return map_id < o.map_id;
    if (version != o.version) return version < o.version;
    return interpreter_config < o.interpreter_config;
  }
  bool operator==(const ArrangementKey& o) const {
    return map_id == o.map_id && version == o.version && interpreter_config == o.interpreter_config;
  }
  std::string ToString() const;
};

// Text-format options: the complete message (every field printed) and its parsing into an
// empty message, then ValidateOptions. An empty text (or only white space) is the defaults
// (DefaultOptions). False with the reason on bad text; the reason starts "request config: ".
std::string OptionsToText(const proto::AlignOptions& options);
bool OptionsFromText(const std::string& text, proto::AlignOptions* out, std::string* why);
// The same for the refinement options alone (what a refinement batch carries: the rest of a
// job's options, ~2 KB a batch, is of no use to a scorer). Parsing validates them as part of
// the defaults; the reason starts "refinement options: ".
std::string RefinementToText(const proto::RefinementOptions& options);
bool RefinementFromText(const std::string& text, proto::RefinementOptions* out, std::string* why);

// ---- arrangements
// An arrangement as received: either the arrangement or why interpretation failed.
struct ArrangementIn {
  ArrangementKey key;
  std::string error;  // non-empty: interpretation failed
  Arrangement arrangement;
  double interpret_ms = 0;
};

// Keys by most recent use, at most `capacity` of them.
template <class Key>
class RecentKeys {
 public:
  explicit RecentKeys(size_t capacity) : capacity_(capacity) {}
  // Whether `key` is held; if so, it becomes the most recently used.
  bool Use(const Key& key) {
    const auto it = where_.find(key);
    if (it == where_.end()) return false;
    order_.splice(order_.begin(), order_, it->second);
    return true;
  }
  // Forgets `key` if held.
  void Erase(const Key& key) {
    const auto it = where_.find(key);
    if (it == where_.end()) return;
    order_.erase(it->second);
    where_.erase(it);
  }
  // Holds `key` as the most recently used; returns the key this pushed out, if one was.
  std::optional<Key> Insert(const Key& key) {
    if (Use(key)) return std::nullopt;
    order_.push_front(key);
    where_.emplace(key, order_.begin());
    if (order_.size() <= capacity_) return std::nullopt;
    Key out = order_.back();
    where_.erase(out);
    order_.pop_back();
    return out;
  }

 private:
  size_t capacity_;
  std::list<Key> order_;  // most recent first
  std::map<Key, typename std::list<Key>::iterator> where_;
};

// How many arrangements of one map id (its versions, with any interpreter options) the
// interpreter keeps published: a robot's map changes with every version and only its newest
// are ever asked for again, so the older ones are withdrawn (Writer::Dispose) and every reader
// drops them. Without this every reader held as many superseded versions as its cache took
// (256), and memory rose through a fleet's first minutes.
inline constexpr size_t kVersionsPerMap = 4;

// The newest `per_map` keys of each map id, in the order they were noted.
class NewestPerMap {
 public:
  explicit NewestPerMap(size_t per_map) : per_map_(per_map) {}
  // Notes `key` as its map's newest; returns the key of that map this pushed out, if one was.
  std::optional<ArrangementKey> Note(const ArrangementKey& key) {
    std::deque<ArrangementKey>& keys = by_map_[key.map_id];
    Remove(keys, key);
    keys.push_back(key);
    if (keys.size() <= per_map_) return std::nullopt;
    ArrangementKey out = keys.front();
    keys.pop_front();
    return out;
  }
  void Forget(const ArrangementKey& key) {
    const auto map = by_map_.find(key.map_id);
    if (map == by_map_.end()) return;
    Remove(map->second, key);
    if (map->second.empty()) by_map_.erase(map);
  }

 private:
  static void Remove(std::deque<ArrangementKey>& keys, const ArrangementKey& key) {
    for (auto it = keys.begin(); it != keys.end(); ++it) {
      if (*it == key) {
        keys.erase(it);
        return;
      }
    }
  }

  size_t per_map_;
  std::map<std::string, std::deque<ArrangementKey>> by_map_;
};

// The arrangements a node has received, the least recently used forgotten beyond `capacity`
// keys, and any its writer withdrew (Erase). Entries are shared so that work in progress keeps
// its arrangements alive after eviction.
class ArrangementCache {
 public:
  explicit ArrangementCache(size_t capacity) : order_(capacity) {}
  void Add(std::shared_ptr<const ArrangementIn> in) {
    const ArrangementKey key = in->key;
    entries_[key] = std::move(in);
    if (const std::optional<ArrangementKey> out = order_.Insert(key)) entries_.erase(*out);
  }
  // Finding an entry makes it the most recently used: what every job needs (a fleet's
  // reference map) stays while one-off robot versions pass through (the least recently used
  // go). A first-in-first-out cache evicted the reference after 64 robot versions, and every
  // job from then on waited for an arrangement that was never sent again.
  std::shared_ptr<const ArrangementIn> Find(const ArrangementKey& key) {
    const auto it = entries_.find(key);
    if (it == entries_.end()) return nullptr;
    order_.Use(key);
    return it->second;
  }
  void Erase(const ArrangementKey& key) {
    entries_.erase(key);
    order_.Erase(key);
  }
  size_t size() const { return entries_.size(); }

 private:
  std::map<ArrangementKey, std::shared_ptr<const ArrangementIn>> entries_;
  RecentKeys<ArrangementKey> order_;
};

// ---- requests
struct Request {
  std::string job_id;
  std::string src_map_id;
  uint64_t src_version = 0;
  std::string dst_map_id;
  uint64_t dst_version = 0;
  std::string config;  // text format; parse with OptionsFromText
  uint32_t timeout_ms = 0;
  std::string client;
};

// The arrangement key of one of a request's two maps under its parsed options: the map is read
// with MapReadingOptions(options, role), so the two maps of a pair may be read differently.
ArrangementKey ArrangementKeyOf(const Request& request, const proto::AlignOptions& options,
                                MapRole role);

// ---- hypothesis batches (round 0 = generated set; 1, 2 = scoring work; 3 = refinement work)
inline constexpr uint32_t kRefineRound = 3;
struct Batch {
  std::string job_id;
  uint32_t round = 0;
  uint32_t batch_index = 0;
  uint32_t batch_count = 1;
  std::string scorer_id;
  uint32_t attempt = 0;
  std::string src_map_id;
  uint64_t src_version = 0;
  std::string dst_map_id;
  uint64_t dst_version = 0;
  uint64_t src_interpreter_config = 0;
  uint64_t dst_interpreter_config = 0;
  uint64_t generated = 0;
  double hypothesize_ms = 0;
  std::string error;
  std::vector<Hypothesis> hypotheses;  // src/dst faces sent only in round 0
  // Round 3 only: each candidate's match score (the start of its refinement, in the order of
  // `hypotheses`) and the job's refinement options in text format (RefinementToText).
  std::vector<double> start_scores;
  std::string options;
  uint64_t incarnation = 0;  // work batches: the coordinator process that wrote it
  uint32_t slot = 0;         // the instance key it travels under (KeySlots), not its identity
};

// ---- scores (round 3: refined candidates)
struct Scores {
  std::string job_id;
  uint32_t round = 0;
  uint32_t batch_index = 0;
  std::string scorer_id;
  uint32_t attempt = 0;
  std::vector<MatchScore> scores;         // rounds 1, 2
  std::vector<RefinedCandidate> refined;  // round 3
  uint64_t incarnation = 0;               // the work batch's
  std::string error;  // non-empty: the scorer failed on the batch (no scores), and why
};

// ---- results
struct Result {
  std::string job_id;
  std::string status;  // "ok", "no_alignment", "error", "timeout"
  std::string error;
  Error::Kind error_kind = Error::Kind::kInternal;
  AlignmentResult result;
  uint32_t scorers_used = 0;
  // The identity of the request answered (echoed: a client checks it is its own).
  std::string client;
  std::string src_map_id;
  uint64_t src_version = 0;
  std::string dst_map_id;
  uint64_t dst_version = 0;
  uint32_t slot = 0;  // the instance key it travels under (KeySlots), not its identity
};

// ---- node status (mapalign/status)
struct DropCounter {
  std::string topic;
  std::string reason;
  uint64_t count = 0;
};
struct NodeStatusRecord {
  std::string node_id, kind, host;
  int32_t pid = 0;
  std::string version;
  uint64_t config_hash = 0;
  double uptime_s = 0;
  uint32_t capacity = 0, load = 0, jobs_in_flight = 0;
  std::vector<std::pair<std::string, double>> oldest_jobs;  // job id, age in seconds
  double results_per_min = 0;
  uint64_t results_total = 0;
  std::vector<DropCounter> drops;
};

// ---- scorers
struct ScorerInfo {
  std::string scorer_id;
  std::string host;
  int32_t pid = 0;
  uint32_t capacity = 1;
  uint32_t threads = 0;
};

}  // namespace mapalign::wire
