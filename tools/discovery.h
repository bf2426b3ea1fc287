// What `mapalign topics`, `echo` and `status` share: the domain's discovery data (every
// participant, writer and reader another process announces, from the built-in DCPSParticipant,
// DCPSPublication and DCPSSubscription topics) and a byte counter for any topic.
//
// TrafficMeter reads a topic WITHOUT its type: its reader's type (a Cyclone "sertype" of our
// own) has the remote type's name and no type information, so it matches every writer of
// that name (final, appendable or mutable, XCDR1 or 2), and its samples are never decoded:
// Cyclone hands each one over as its size. It never builds a type from discovered type
// information: on Debian's Cyclone DDS 0.10 that aborts on the first sample of any topic
// with a string key (ros2-wire-notes.md, upstream #1637 / #2185).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mapalign/wire/dds.h"

namespace mapalign::cli {

// "CYCLONEDDS_URI=<value>", or a note that it is unset (Cyclone's defaults: multicast on the
// first interface), for messages about a pipeline that cannot be found.
std::string CycloneConfigNote();

struct ParticipantInfo {
  std::string host, process;
  int pid = 0;
};

struct EndpointInfo {
  std::string guid;              // hex, 32 digits
  std::string participant_guid;  // hex
  bool writer = false;
  bool keyed = false;  // from the GUID's entity kind
  std::string topic, type;
  std::string reliability;           // "reliable" / "best_effort"
  std::string durability;            // "volatile" / "transient_local" / "transient" / "persistent"
  std::string history;               // "keep_last N" / "keep_all"
  int64_t liveliness_lease_ms = -1;  // -1: infinite
  bool type_info = false;            // the endpoint publishes XTypes type information
};

class Discovery {
 public:
  explicit Discovery(const wire::Participant& participant);
  ~Discovery();
  Discovery(const Discovery&) = delete;
  Discovery& operator=(const Discovery&) = delete;

  // Takes what discovery brought since the last call (new and vanished endpoints).
  void Poll();
  // Every live endpoint of other participants, by GUID.
  const std::map<std::string, EndpointInfo>& endpoints() const { return endpoints_; }
  // Who runs an endpoint: host and process from the participant's properties (Cyclone
  // announces __Hostname, __ProcessName, __Pid), else its GUID prefix.
  std::string Owner(const EndpointInfo& e) const;
  const ParticipantInfo* ParticipantOf(const EndpointInfo& e) const;

 private:
  void TakeEndpoints(dds_entity_t reader, bool writers);
  void TakeParticipants();

  dds_entity_t participants_ = 0, publications_ = 0, subscriptions_ = 0;
  std::string self_;  // our participant's GUID: its endpoints are not listed
  std::map<std::string, ParticipantInfo> participant_info_;
  std::map<std::string, EndpointInfo> endpoints_;
};

// Counts the samples and serialized bytes arriving on one topic of one type (see above).
// Best effort and volatile: it never slows a writer down and gets no history.
class TrafficMeter {
 public:
  TrafficMeter(const wire::Participant& participant, const std::string& topic,
               const std::string& type, bool keyed);
  ~TrafficMeter();
  TrafficMeter(const TrafficMeter&) = delete;
  TrafficMeter& operator=(const TrafficMeter&) = delete;

  bool ok() const { return reader_ > 0; }
  const std::string& error() const { return error_; }
  // Takes what arrived; returns the totals so far.
  void Poll();
  uint64_t samples() const { return samples_; }
  uint64_t bytes() const { return bytes_; }

 private:
  dds_entity_t topic_ = 0, reader_ = 0;
  std::string error_;
  uint64_t samples_ = 0, bytes_ = 0;
};

// Seconds since the epoch, for JSON lines.
double UnixSeconds();
// "1.2 KB", "3.4 MB": a byte count for tables.
std::string HumanBytes(double bytes);
// stdout is a terminal.
bool StdoutIsTerminal();

}  // namespace mapalign::cli
