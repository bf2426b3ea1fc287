#include "discovery.h"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mapalign::cli {
namespace {

std::string Hex(const unsigned char* v, size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < n; ++i) {
    out += digits[v[i] >> 4];
    out += digits[v[i] & 15];
  }
  return out;
}

std::string GuidHex(const dds_guid_t& g) { return Hex(g.v, sizeof g.v); }

std::string Prop(const dds_qos_t* qos, const char* name) {
  char* value = nullptr;
  if (qos == nullptr || !dds_qget_prop(qos, name, &value) || value == nullptr) return "";
  std::string out = value;
  dds_free(value);
  return out;
}

void DescribeQos(const dds_qos_t* qos, EndpointInfo* e) {
  dds_reliability_kind_t reliability = DDS_RELIABILITY_BEST_EFFORT;
  dds_duration_t blocking = 0;
  // The defaults when a QoS is absent from discovery: readers best effort, writers reliable.
  if (!dds_qget_reliability(qos, &reliability, &blocking)) {
    reliability = e->writer ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT;
  }
  e->reliability = reliability == DDS_RELIABILITY_RELIABLE ? "reliable" : "best_effort";
  dds_durability_kind_t durability = DDS_DURABILITY_VOLATILE;
  (void)dds_qget_durability(qos, &durability);
  switch (durability) {
    case DDS_DURABILITY_VOLATILE:
      e->durability = "volatile";
      break;
    case DDS_DURABILITY_TRANSIENT_LOCAL:
      e->durability = "transient_local";
      break;
    case DDS_DURABILITY_TRANSIENT:
      e->durability = "transient";
      break;
    case DDS_DURABILITY_PERSISTENT:
      e->durability = "persistent";
      break;
  }
  dds_history_kind_t history = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  (void)dds_qget_history(qos, &history, &depth);
  e->history = history == DDS_HISTORY_KEEP_ALL ? "keep_all" : "keep_last " + std::to_string(depth);
  dds_liveliness_kind_t liveliness;
  dds_duration_t lease = DDS_INFINITY;
  if (dds_qget_liveliness(qos, &liveliness, &lease) && lease != DDS_INFINITY) {
    e->liveliness_lease_ms = lease / 1000000;
  }
}

// The opaque type of TrafficMeter: a sample is only its serialized size. Every instance is
// the same one (KEEP_ALL keeps every sample), nothing is ever written with it, and nothing of
// the payload is read or kept.
struct SizeOnly : ddsi_serdata {
  size_t size = 0;
};

ddsi_serdata* MakeSizeOnly(const ddsi_sertype* type, ddsi_serdata_kind kind, size_t size) {
  auto* d = new SizeOnly;
  ddsi_serdata_init(d, type, kind);
  d->hash = 0;
  d->size = size;
  return d;
}
bool EqKey(const ddsi_serdata*, const ddsi_serdata*) { return true; }
uint32_t GetSize(const ddsi_serdata* d) {
  return static_cast<uint32_t>(static_cast<const SizeOnly*>(d)->size);
}
ddsi_serdata* FromSer(const ddsi_sertype* t, ddsi_serdata_kind k, const struct nn_rdata*,
                      size_t size) {
  return MakeSizeOnly(t, k, size);
}
ddsi_serdata* FromSerIov(const ddsi_sertype* t, ddsi_serdata_kind k, ddsrt_msg_iovlen_t,
                         const ddsrt_iovec_t*, size_t size) {
  return MakeSizeOnly(t, k, size);
}
ddsi_serdata* FromKeyhash(const ddsi_sertype* t, const struct ddsi_keyhash*) {
  return MakeSizeOnly(t, SDK_KEY, 0);
}
ddsi_serdata* FromSample(const ddsi_sertype*, ddsi_serdata_kind, const void*) { return nullptr; }
void ToSer(const ddsi_serdata*, size_t, size_t size, void* buf) { std::memset(buf, 0, size); }
ddsi_serdata* ToSerRef(const ddsi_serdata* d, size_t, size_t size, ddsrt_iovec_t* ref) {
  ref->iov_base = std::calloc(1, size > 0 ? size : 1);
  ref->iov_len = static_cast<ddsrt_iov_len_t>(size);
  return ddsi_serdata_ref(d);
}
void ToSerUnref(ddsi_serdata* d, const ddsrt_iovec_t* ref) {
  std::free(ref->iov_base);
  ddsi_serdata_unref(d);
}
bool ToSample(const ddsi_serdata* d, void* sample, void**, void*) {
  if (sample != nullptr) *static_cast<uint64_t*>(sample) = static_cast<const SizeOnly*>(d)->size;
  return true;
}
ddsi_serdata* ToUntyped(const ddsi_serdata* d) {
  ddsi_serdata* u = MakeSizeOnly(d->type, SDK_KEY, 0);
  u->type = nullptr;
  return u;
}
bool UntypedToSample(const ddsi_sertype*, const ddsi_serdata*, void* sample, void**, void*) {
  if (sample != nullptr) *static_cast<uint64_t*>(sample) = 0;
  return true;
}
void FreeSerdata(ddsi_serdata* d) { delete static_cast<SizeOnly*>(d); }
size_t Print(const ddsi_sertype*, const ddsi_serdata* d, char* buf, size_t size) {
  const int n = std::snprintf(buf, size, "(%zu bytes)", static_cast<const SizeOnly*>(d)->size);
  return n < 0 ? 0 : static_cast<size_t>(n);
}
void GetKeyhash(const ddsi_serdata*, struct ddsi_keyhash* buf, bool) {
  std::memset(buf, 0, sizeof *buf);
}
const ddsi_serdata_ops kSizeOnlyOps = {
    EqKey,       GetSize,  FromSer,    FromSerIov, FromKeyhash, FromSample,
    ToSer,       ToSerRef, ToSerUnref, ToSample,   ToUntyped,   UntypedToSample,
    FreeSerdata, Print,    GetKeyhash, nullptr,    nullptr};

void FreeSertype(ddsi_sertype* t) {
  ddsi_sertype_fini(t);
  delete t;
}
void ZeroSamples(const ddsi_sertype*, void* samples, size_t count) {
  std::memset(samples, 0, count * sizeof(uint64_t));
}
void ReallocSamples(void** ptrs, const ddsi_sertype*, void* old, size_t old_count, size_t count) {
  auto* n =
      static_cast<uint64_t*>(std::realloc(old, std::max<size_t>(count, 1) * sizeof(uint64_t)));
  if (count > old_count) std::memset(n + old_count, 0, (count - old_count) * sizeof(uint64_t));
  for (size_t i = 0; i < count; ++i) ptrs[i] = n + i;
}
void FreeSamples(const ddsi_sertype*, void** ptrs, size_t, dds_free_op_t op) {
  if ((op & DDS_FREE_ALL_BIT) && ptrs != nullptr) std::free(ptrs[0]);
}
bool SertypeEqual(const ddsi_sertype*, const ddsi_sertype*) { return true; }
uint32_t SertypeHash(const ddsi_sertype*) { return 0; }
const ddsi_sertype_ops kSizeOnlyTypeOps = {
    ddsi_sertype_v0, nullptr, FreeSertype, ZeroSamples, ReallocSamples, FreeSamples, SertypeEqual,
    SertypeHash,     nullptr, nullptr,     nullptr,     nullptr,        nullptr,     nullptr};

}  // namespace

std::string CycloneConfigNote() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0') {
    return "CYCLONEDDS_URI unset: Cyclone's default configuration";
  }
  return std::string("CYCLONEDDS_URI=") + uri;
}

Discovery::Discovery(const wire::Participant& participant) {
  dds_guid_t self;
  if (dds_get_guid(participant.get(), &self) == DDS_RETCODE_OK) self_ = GuidHex(self);
  participants_ = wire::Check(
      dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
      "reading DCPSParticipant");
  publications_ = wire::Check(
      dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "reading DCPSPublication");
  subscriptions_ = wire::Check(
      dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "reading DCPSSubscription");
}

Discovery::~Discovery() {
  for (dds_entity_t r : {participants_, publications_, subscriptions_}) {
    if (r > 0) dds_delete(r);
  }
}

void Discovery::Poll() {
  TakeParticipants();
  TakeEndpoints(publications_, true);
  TakeEndpoints(subscriptions_, false);
}

void Discovery::TakeParticipants() {
  for (;;) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    const int n = dds_take(participants_, samples, infos, 16, 16);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      const std::string guid = GuidHex(p->key);
      if (!infos[i].valid_data) {
        participant_info_.erase(guid);
        continue;
      }
      ParticipantInfo info;
      info.host = Prop(p->qos, "__Hostname");
      info.process = Prop(p->qos, "__ProcessName");
      info.pid = std::atoi(Prop(p->qos, "__Pid").c_str());
      participant_info_[guid] = info;
    }
    dds_return_loan(participants_, samples, n);
    if (n < 16) return;
  }
}

void Discovery::TakeEndpoints(dds_entity_t reader, bool writers) {
  for (;;) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    const int n = dds_take(reader, samples, infos, 16, 16);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      const auto* p = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      const std::string guid = GuidHex(p->key);
      if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) {
        endpoints_.erase(guid);
        continue;
      }
      EndpointInfo e;
      e.guid = guid;
      e.participant_guid = GuidHex(p->participant_key);
      if (e.participant_guid == self_) continue;
      e.writer = writers;
      // RTPS entity kinds: 0x02 writer with key, 0x03 without; 0x07 reader with key, 0x04 without.
      const unsigned char kind = p->key.v[15];
      e.keyed = kind == 0x02 || kind == 0x07;
      e.topic = p->topic_name ? p->topic_name : "";
      e.type = p->type_name ? p->type_name : "";
      DescribeQos(p->qos, &e);
      const dds_typeinfo_t* type_info = nullptr;
      e.type_info =
          dds_builtintopic_get_endpoint_type_info(const_cast<dds_builtintopic_endpoint_t*>(p),
                                                  &type_info) == DDS_RETCODE_OK &&
          type_info != nullptr;
      endpoints_[guid] = std::move(e);
    }
    dds_return_loan(reader, samples, n);
    if (n < 16) return;
  }
}

const ParticipantInfo* Discovery::ParticipantOf(const EndpointInfo& e) const {
  const auto it = participant_info_.find(e.participant_guid);
  return it == participant_info_.end() ? nullptr : &it->second;
}

std::string Discovery::Owner(const EndpointInfo& e) const {
  const ParticipantInfo* p = ParticipantOf(e);
  if (p != nullptr && (!p->host.empty() || !p->process.empty())) {
    return (p->host.empty() ? "?" : p->host) + " " + (p->process.empty() ? "?" : p->process) +
           (p->pid > 0 ? "[" + std::to_string(p->pid) + "]" : "");
  }
  return "guid " + e.participant_guid.substr(0, 24);  // the GUID prefix
}

TrafficMeter::TrafficMeter(const wire::Participant& participant, const std::string& topic,
                           const std::string& type, bool keyed) {
  // The topic owns the sertype from here (its free op deletes it); on failure it is leaked
  // rather than risk freeing what Cyclone may hold.
  auto* sertype = new ddsi_sertype;
  std::memset(static_cast<void*>(sertype), 0, sizeof *sertype);
  ddsi_sertype_init(sertype, type.c_str(), &kSizeOnlyTypeOps, &kSizeOnlyOps, !keyed);
  topic_ = dds_create_topic_sertype(participant.get(), topic.c_str(), &sertype, nullptr, nullptr,
                                    nullptr);
  if (topic_ < 0) {
    error_ = std::string("cannot make a counting topic: ") + dds_strretcode(topic_);
    topic_ = 0;
    return;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_data_representation_id_t representations[2] = {DDS_DATA_REPRESENTATION_XCDR1,
                                                     DDS_DATA_REPRESENTATION_XCDR2};
  dds_qset_data_representation(qos, 2, representations);
  reader_ = dds_create_reader(participant.get(), topic_, qos, nullptr);
  dds_delete_qos(qos);
  if (reader_ < 0) {
    error_ = std::string("cannot make a counting reader: ") + dds_strretcode(reader_);
    reader_ = 0;
  }
}

TrafficMeter::~TrafficMeter() {
  if (reader_ > 0) dds_delete(reader_);
  if (topic_ > 0) dds_delete(topic_);
}

void TrafficMeter::Poll() {
  if (reader_ <= 0) return;
  for (;;) {
    struct ddsi_serdata* data[64];
    dds_sample_info_t infos[64];
    const int n = dds_takecdr(reader_, data, 64, infos, 0);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) {
        ++samples_;
        bytes_ += ddsi_serdata_size(data[i]);
      }
      ddsi_serdata_unref(data[i]);
    }
    if (n < 64) return;
  }
}

double UnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string HumanBytes(double bytes) {
  char buf[32];
  if (bytes < 1000) {
    std::snprintf(buf, sizeof buf, "%.0f B", bytes);
  } else if (bytes < 1e6) {
    std::snprintf(buf, sizeof buf, "%.1f KB", bytes / 1e3);
  } else if (bytes < 1e9) {
    std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f GB", bytes / 1e9);
  }
  return buf;
}

bool StdoutIsTerminal() { return isatty(STDOUT_FILENO) == 1; }

}  // namespace mapalign::cli
