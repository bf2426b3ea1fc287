#include "mapalign/wire/dds.h"

#include <chrono>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "mapalign/core.h"
#include "mapalign/wire/security.h"

namespace mapalign::wire {
namespace {

// Owns a dds_qos_t for the duration of an entity creation.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

void Apply(const TopicQos& q, bool reader, dds_qos_t* qos) {
  // Everything the pipeline sends matters: never best effort. The blocking time bounds how
  // long a write waits for a slow reader's acknowledgements before failing.
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(qos, q.durability == Durability::kTransientLocal
                               ? DDS_DURABILITY_TRANSIENT_LOCAL
                               : DDS_DURABILITY_VOLATILE);
  if (reader ? q.reader_keep_all : q.keep_all) {
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    // What a late joiner gets: still the last sample per instance.
    dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, 1, -1, -1, -1);
  } else {
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  }
  if (q.liveliness_lease_ms > 0) {
    dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(q.liveliness_lease_ms));
  }
  if (reader && (q.reader_max_samples > 0 || q.reader_max_instances > 0)) {
    dds_qset_resource_limits(qos, q.reader_max_samples > 0 ? q.reader_max_samples : -1,
                             q.reader_max_instances > 0 ? q.reader_max_instances : -1, -1);
  }
}

// Escapes a value for an XML attribute.
std::string Attribute(const std::string& v) {
  std::string out;
  for (char ch : v) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

// MAPALIGN_IFACE (one interface name) and MAPALIGN_PEERS (addresses, comma-separated) become
// a configuration fragment appended to CYCLONEDDS_URI before the first participant: Cyclone
// appends list elements of later fragments (every peer counts) and an XML file cannot make a
// list out of one variable, nor drop its automatic interface when one is named
// (configs/cyclonedds/lan.xml names none).
void ApplyNetworkEnvironment() {
  const char* iface = std::getenv("MAPALIGN_IFACE");
  const char* peers = std::getenv("MAPALIGN_PEERS");
  const bool has_iface = iface && *iface, has_peers = peers && *peers;
  if (!has_iface && !has_peers) return;
  std::string fragment = "<CycloneDDS><Domain Id=\"any\">";
  if (has_iface) {
    fragment += "<General><Interfaces><NetworkInterface name=\"" + Attribute(iface) +
                "\"/></Interfaces></General>";
  }
  if (has_peers) {
    fragment += "<Discovery><Peers>";
    std::stringstream list(peers);
    for (std::string peer; std::getline(list, peer, ',');) {
      const size_t b = peer.find_first_not_of(" \t"), e = peer.find_last_not_of(" \t");
      if (b == std::string::npos) continue;
      fragment += "<Peer address=\"" + Attribute(peer.substr(b, e - b + 1)) + "\"/>";
    }
    fragment += "</Peers></Discovery>";
  }
  fragment += "</Domain></CycloneDDS>";
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const std::string combined = uri && *uri ? std::string(uri) + "," + fragment : fragment;
  setenv("CYCLONEDDS_URI", combined.c_str(), 1);
}

// With security on, the domain is created explicitly from CYCLONEDDS_URI's configuration plus
// the <Security> section (the environment is left as it is: `launch` gives each child its own
// identity). Returns the domain when this call created it (the caller deletes it), 0 when it
// exists already (another participant of this process on the same domain).
dds_entity_t CreateSecureDomain(int domain, const SecurityFiles& files) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const std::string config =
      (uri && *uri ? std::string(uri) + "," : std::string()) + SecurityConfig(files);
  const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(domain), config.c_str());
  if (d == DDS_RETCODE_PRECONDITION_NOT_MET) return 0;
  if (d < 0) {
    throw Error(Error::Kind::kInput,
                "DDS Security: creating domain " + std::to_string(domain) + " with the " +
                    "credentials of " + files.dir + " failed: " + dds_strretcode(d) +
                    " (the DDS log line before this says which file or check failed)");
  }
  return d;
}

}  // namespace

void NoteParticipantCreated();

void Entity::Reset() {
  if (handle_ > 0) dds_delete(handle_);
  handle_ = 0;
}

dds_entity_t Check(dds_entity_t rc, const std::string& what) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    const SecurityFiles* security = ActiveSecurity();
    throw Error(Error::Kind::kInput,
                "DDS Security: " + what + " is not allowed by the permissions of " +
                    (security ? security->dir : std::string("this identity")) +
                    " (configs/secure/permissions/<role>.xml: what each role may read and write)");
  }
  if (rc < 0) {
    // Creating entities fails on a bad DDS configuration (an unknown element, a receive
    // buffer above the kernel's limit, no free participant index): a configuration error.
    throw Error(Error::Kind::kConfig,
                "DDS: " + what + " failed: " + dds_strretcode(rc) +
                    " (is CYCLONEDDS_URI a valid configuration? see configs/cyclonedds/)");
  }
  return rc;
}

TopicQos QosOf(const std::string& topic) {
  TopicQos q;
  const std::string t = topic;
  if (t == kMapsTopic || t == kArrangementsTopic || t == kRequestsTopic || t == kResultsTopic ||
      t == kHypothesesTopic || t == kWorkTopic) {
    // Late joiners (a restarted node, a scorer started mid-job) get the last sample per key.
    q.durability = Durability::kTransientLocal;
    q.keep_all = true;
  } else if (t == kScorersTopic) {
    q.durability = Durability::kTransientLocal;
    q.liveliness_lease_ms = kScorerLeaseMs;
  } else if (t == kStatusTopic) {
    // The latest status per node; a late reader gets every live node's.
    q.durability = Durability::kTransientLocal;
    q.reader_keep_all = false;
    q.liveliness_lease_ms = kStatusLeaseMs;
  }
  if (t == kRobotMapsTopic || t == kPlacementsTopic || t.rfind("rt/", 0) == 0) {
    // The latest per robot is all that matters (a newer map or placement supersedes the
    // older ones), and a late reader gets it. ROS 2 latches maps and tf_static the same way
    // (RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1).
    q.durability = Durability::kTransientLocal;
    q.reader_keep_all = false;
  }
  // kScoresTopic: volatile; a score batch only matters to the coordinator that asked for it.
  if (t == kScoresTopic) q.keep_all = true;

  // Every reader is bounded (issue 8): what a node may hold at once, far above what it holds
  // between two takes (a restarted coordinator gets every live round-0 batch and 1024 results,
  // a late scorer every live work batch at once; a map sample is up to 256 MiB).
  if (t == kMapsTopic) {
    q.reader_max_samples = 256;
  } else if (t == kArrangementsTopic) {
    q.reader_max_samples = 1024;
  } else if (t == kHypothesesTopic || t == kWorkTopic || t == kScoresTopic) {
    q.reader_max_samples = 16384;
  } else {
    q.reader_max_samples = 8192;  // requests, results, scorers, status, fleet, ROS 2 maps
  }
  q.reader_max_instances = q.reader_max_samples;
  return q;
}

Participant::Participant(int domain) {
  static std::once_flag network_environment;
  std::call_once(network_environment, ApplyNetworkEnvironment);
  NoteParticipantCreated();
  const SecurityFiles* security = ActiveSecurity();
  if (!security) {
    entity_ =
        Entity(Check(dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr),
                     "creating the participant on domain " + std::to_string(domain)));
    return;
  }
  // Deleted after the participant (members go in reverse order): a secure domain left to the
  // end of the process crashed in its threads' cipher calls once OpenSSL had been cleaned up
  // at exit.
  domain_ = Entity(CreateSecureDomain(domain, *security));
  const dds_entity_t p =
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (p < 0) {
    // The plugins check the files when the participant is made: a certificate not signed by
    // the identity CA, expired or not yet valid, a document with a bad signature, a grant
    // that does not name the certificate's subject or this domain.
    throw Error(Error::Kind::kInput,
                "DDS Security: creating the participant on domain " + std::to_string(domain) +
                    " with the credentials of " + security->dir + " failed: " + dds_strretcode(p) +
                    " (the DDS log line before this says which file or check failed)");
  }
  entity_ = Entity(p);
}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
             const std::string& name)
    : name_(name) {
  Qos qos;
  Apply(QosOf(name), false, qos.get());
  entity_ = Entity(
      Check(dds_create_topic(participant.get(), descriptor, name.c_str(), qos.get(), nullptr),
            "creating topic " + name));
}

Writer::Writer(const Topic& topic) : Writer(topic, QosOf(topic.name())) {}

Writer::Writer(const Topic& topic, const TopicQos& q) : topic_(topic.name()) {
  Qos qos;
  Apply(q, false, qos.get());
  const dds_entity_t participant = dds_get_participant(topic.get());
  entity_ = Entity(Check(dds_create_writer(participant, topic.get(), qos.get(), nullptr),
                         "creating a writer on " + topic_));
}

void Writer::Write(const void* sample) {
  const dds_return_t rc = dds_write(entity_.get(), sample);
  if (rc < 0) {
    throw Error(Error::Kind::kInternal,
                "DDS: writing on " + topic_ + " failed: " + dds_strretcode(rc));
  }
}

void Writer::Unregister(const void* key_sample) {
  (void)dds_unregister_instance(entity_.get(), key_sample);
}

void Writer::Dispose(const void* key_sample) {
  (void)dds_dispose(entity_.get(), key_sample);
  // Unregistered too, or the writer would hold every instance it ever disposed.
  (void)dds_unregister_instance(entity_.get(), key_sample);
}

uint32_t Writer::Matched() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(entity_.get(), &st) < 0) return 0;
  return st.current_count;
}

bool Writer::WaitMatched(uint32_t count, int64_t timeout_ms) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (Matched() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

Reader::Reader(const Topic& topic) : Reader(topic, QosOf(topic.name())) {}

Reader::Reader(const Topic& topic, const TopicQos& q) : topic_(topic.name()) {
  Qos qos;
  Apply(q, true, qos.get());
  const dds_entity_t participant = dds_get_participant(topic.get());
  entity_ = Entity(Check(dds_create_reader(participant, topic.get(), qos.get(), nullptr),
                         "creating a reader on " + topic_));
  Check(dds_set_status_mask(entity_.get(), DDS_DATA_AVAILABLE_STATUS),
        "setting the status mask of the reader on " + topic_);
}

uint32_t Reader::Matched() const {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(entity_.get(), &st) < 0) return 0;
  return st.current_count;
}

WaitSet::WaitSet(const Participant& participant)
    : entity_(Check(dds_create_waitset(participant.get()), "creating a waitset")) {}

void WaitSet::Attach(const Reader& reader) {
  Check(dds_waitset_attach(entity_.get(), reader.get(), reader.get()),
        "attaching the reader on " + reader.topic() + " to a waitset");
}

void WaitSet::Wait(int64_t timeout_ms) {
  (void)dds_waitset_wait(entity_.get(), nullptr, 0, DDS_MSECS(timeout_ms));
}

}  // namespace mapalign::wire
