// The DDS entities of one pipeline node: its participant, one topic per name (type and QoS
// from the name: DescriptorOf, QosOf), the readers it takes from, all attached to its one
// wait set, and the writers it publishes with. Every node main sets itself up through this,
// so QoS and entity lifetimes are decided in one place.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "mapalign/wire/convert.h"
#include "mapalign/wire/dds.h"

namespace mapalign::wire {

// The type of a pipeline topic (kMapsTopic ... kPlacementsTopic); throws Error(kInternal) for
// any other name (ROS 2 topics take their descriptor explicitly).
const dds_topic_descriptor_t* DescriptorOf(const std::string& topic);

class Node {
 public:
  explicit Node(int domain);
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  // A reader on `topic`, attached to the wait set. The reference lives as long as the node.
  Reader& Subscribe(const std::string& topic);
  // A writer on `topic`. The reference lives as long as the node.
  Writer& Publish(const std::string& topic);
  // Returns after data arrives on a reader or `timeout_ms` passes.
  void Wait(int64_t timeout_ms) { waitset_.Wait(timeout_ms); }
  int domain() const { return domain_; }
  const Participant& participant() const { return participant_; }

 private:
  const Topic& TopicNamed(const std::string& name);

  int domain_;
  // Declared parent first: members are destroyed children first.
  Participant participant_;
  WaitSet waitset_;
  std::map<std::string, std::unique_ptr<Topic>> topics_;
  std::vector<std::unique_ptr<Reader>> readers_;
  std::vector<std::unique_ptr<Writer>> writers_;
};

// The instance keys (slots) a writer of batches or results uses: the lowest free slot for a
// sample whose identity holds none, the same slot again for one that holds one already (a
// reassigned batch updates its instance), and the slot back once the sample is withdrawn.
// Bounded by the samples live at once, where keys made of the identity (job ids) grew with
// every job (see HypothesisBatch in idl/mapalign.idl).
template <class Id>
class KeySlots {
 public:
  // The slot of `id`, taken now if it holds none.
  uint32_t Acquire(const Id& id) {
    auto it = held_.find(id);
    if (it != held_.end()) return it->second;
    uint32_t slot = next_;
    if (free_.empty()) {
      ++next_;
    } else {
      slot = *free_.begin();
      free_.erase(free_.begin());
    }
    held_.emplace(id, slot);
    return slot;
  }
  // The slot `id` held, now free again; false when it held none.
  bool Release(const Id& id, uint32_t* slot) {
    auto it = held_.find(id);
    if (it == held_.end()) return false;
    *slot = it->second;
    free_.insert(it->second);
    held_.erase(it);
    return true;
  }
  size_t held() const { return held_.size(); }

 private:
  std::map<Id, uint32_t> held_;
  std::set<uint32_t> free_;  // slots below next_ that are not held
  uint32_t next_ = 0;
};

// A batch is (job, round, batch_index); a result is (job, client).
using BatchId = std::tuple<std::string, uint32_t, uint32_t>;
inline BatchId IdOf(const Batch& b) { return {b.job_id, b.round, b.batch_index}; }
using ResultId = std::pair<std::string, std::string>;
inline ResultId IdOf(const Result& r) { return {r.job_id, r.client}; }

// Runs f() on behalf of one sample read on `topic`: an exception (a stage that throws on what
// it was given, a failed allocation) drops that sample with the reason instead of ending the
// process. Every handler of network input runs under this.
template <class F>
void Guarded(const std::string& topic, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    Drop(topic, std::string("handling it failed: ") + e.what());
  }
}

// Takes every sample on `reader`; each valid one that converts (FromWire with `limits`) goes to
// on(Plain&&), a bad one is dropped with its reason (Drop), and so is one whose handling
// throws (Guarded). Invalid samples (instance state changes) are skipped: a node that needs
// them takes with Reader::TakeEach.
template <class Wire, class Plain, class F>
int TakeValid(Reader& reader, const Limits& limits, F&& on) {
  return reader.TakeEach<Wire>([&](const Wire& s, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    Guarded(reader.topic(), [&] {
      Plain plain;
      std::string why;
      if (!FromWire(s, limits, &plain, &why)) return Drop(reader.topic(), why);
      on(std::move(plain));
    });
  });
}

// Takes every sample on an arrangements reader: each arrangement that converts goes to
// on_arrangement(ArrangementIn&&), and the key of each one its writer disposed to
// on_gone(const ArrangementKey&): the interpreter withdrew it (a superseded map version) and
// never counts it as sent again, so a reader drops its copy. Bad samples are dropped as in
// TakeValid; an instance merely left by its writer (a stopped interpreter) is kept.
template <class F, class G>
int TakeArrangements(Reader& reader, const Limits& limits, F&& on_arrangement, G&& on_gone) {
  return reader.TakeEach<mapalign_wire_ArrangementSample>(
      [&](const mapalign_wire_ArrangementSample& s, const dds_sample_info_t& info) {
        Guarded(reader.topic(), [&] {
          std::string why;
          if (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED) {
            ArrangementKey key;
            if (!KeyFromWire(s, limits, &key, &why)) return Drop(reader.topic(), why);
            return on_gone(key);
          }
          if (!info.valid_data) return;
          ArrangementIn in;
          if (!FromWire(s, limits, &in, &why)) return Drop(reader.topic(), why);
          on_arrangement(std::move(in));
        });
      });
}

}  // namespace mapalign::wire
