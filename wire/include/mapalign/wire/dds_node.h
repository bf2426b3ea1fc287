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

// The instance keys (slots) a writer of batches uses: the lowest free slot for a batch not
// held yet, the same slot again for a batch already held (a reassignment updates its
// instance), and the slot back once the batch is withdrawn. Bounded by the batches held at
// once, where keys made of the batch identity grew with every job (see HypothesisBatch).
class KeySlots {
 public:
  // The slot of (job, round, batch_index), taken now if the batch holds none.
  uint32_t Acquire(const Batch& b);
  // The slot the batch held, now free again; false when it held none.
  bool Release(const Batch& b, uint32_t* slot);
  size_t held() const { return held_.size(); }

 private:
  using Id = std::tuple<std::string, uint32_t, uint32_t>;
  std::map<Id, uint32_t> held_;
  std::set<uint32_t> free_;  // slots below next_ that are not held
  uint32_t next_ = 0;
};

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

}  // namespace mapalign::wire
