// fastdds_ros_reader: what a ROS 2 node on rmw_fastrtps would see of the fleet, read with Fast
// DDS 2.9 alone (nothing of mapalign): rt/tf_static (tf2_msgs/TFMessage) and a merged map topic
// (nav_msgs/OccupancyGrid). The two types are written by hand with fastcdr instead of generated
// by fastddsgen (which needs Java), straight from the ROS 2 wire layout
// (shared/reference/ros2-wire-notes.md): keyless final structs in XCDR1 (plain CDR).
//
//   fastdds_ros_reader --domain N [--grid-topic rt/map_merged] [--timeout S] [--min-transforms K]
//
// Prints one JSON line per topic ({"tf":[...]} then {"grid":{...}}) once at least K transforms
// and one grid have arrived; exit 0, or 1 on timeout (2 on bad usage or a DDS failure).
// Discovery is loopback-only unicast, to match configs/cyclonedds/loopback.xml.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;
using eprosima::fastrtps::types::ReturnCode_t;

// --- The ROS 2 messages, field for field in wire order ---------------------------------------

struct Time {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};
struct Header {
  Time stamp;
  std::string frame_id;
};
struct Vec3 {
  double x = 0, y = 0, z = 0;
};
struct Quaternion {
  double x = 0, y = 0, z = 0, w = 1;
};
struct TransformStamped {
  Header header;
  std::string child_frame_id;
  Vec3 translation;
  Quaternion rotation;
};
struct TFMessage {
  std::vector<TransformStamped> transforms;
};
struct OccupancyGrid {
  Header header;
  Time map_load_time;
  float resolution = 0;
  uint32_t width = 0, height = 0;
  Vec3 position;
  Quaternion orientation;
  std::vector<int8_t> data;
};

// One description of each layout drives reading, writing and sizing, so the three cannot
// disagree. `Io` provides operator() for the primitives and strings, Count for a sequence
// length (reading: bounded by what is left of the payload), and Bytes for sequence<int8>.
template <class Io>
void Visit(Io& io, Time& t) {
  io(t.sec);
  io(t.nanosec);
}
template <class Io>
void Visit(Io& io, Header& h) {
  Visit(io, h.stamp);
  io(h.frame_id);
}
template <class Io>
void Visit(Io& io, Vec3& v) {
  io(v.x), io(v.y), io(v.z);
}
template <class Io>
void Visit(Io& io, Quaternion& q) {
  io(q.x), io(q.y), io(q.z), io(q.w);
}
template <class Io>
void Visit(Io& io, TFMessage& m) {
  // The smallest TransformStamped on the wire: 8 stamp + 2 x (4 + 1) strings + 7 doubles.
  m.transforms.resize(io.Count(static_cast<uint32_t>(m.transforms.size()), 8 + 10 + 56));
  for (TransformStamped& t : m.transforms) {
    Visit(io, t.header);
    io(t.child_frame_id);
    Visit(io, t.translation);
    Visit(io, t.rotation);
  }
}
template <class Io>
void Visit(Io& io, OccupancyGrid& g) {
  Visit(io, g.header);
  Visit(io, g.map_load_time);
  io(g.resolution);
  io(g.width);
  io(g.height);
  Visit(io, g.position);
  Visit(io, g.orientation);
  io.Bytes(g.data);
}

class CdrWriter {
 public:
  explicit CdrWriter(Cdr& cdr) : cdr_(cdr) {}
  template <class T>
  void operator()(T& v) {
    cdr_ << v;
  }
  uint32_t Count(uint32_t n, size_t) {
    cdr_ << n;
    return n;
  }
  void Bytes(std::vector<int8_t>& v) {
    cdr_ << static_cast<uint32_t>(v.size());
    cdr_.serializeArray(v.data(), v.size());
  }

 private:
  Cdr& cdr_;
};

class CdrReader {
 public:
  CdrReader(Cdr& cdr, size_t payload_size) : cdr_(cdr), size_(payload_size) {}
  template <class T>
  void operator()(T& v) {
    cdr_ >> v;
  }
  // A corrupt count must not make us allocate gigabytes: no sequence holds more elements than
  // the bytes left could encode.
  uint32_t Count(uint32_t, size_t min_element_size) {
    uint32_t n = 0;
    cdr_ >> n;
    if (n > Left() / min_element_size) {
      throw eprosima::fastcdr::exception::NotEnoughMemoryException("sequence longer than payload");
    }
    return n;
  }
  void Bytes(std::vector<int8_t>& v) {
    v.resize(Count(0, 1));
    cdr_.deserializeArray(v.data(), v.size());
  }

 private:
  size_t Left() const {
    const size_t used = cdr_.getSerializedDataLength();
    return used < size_ ? size_ - used : 0;
  }
  Cdr& cdr_;
  size_t size_;
};

// Bytes of the CDR body, with XCDR1's alignment: every primitive at a multiple of its size,
// counted from the start of the body (after the 4-byte encapsulation header).
class CdrSizer {
 public:
  template <class T>
  void operator()(T&) {
    Primitive(sizeof(T));
  }
  void operator()(std::string& s) {
    Primitive(4);
    size_ += s.size() + 1;
  }
  uint32_t Count(uint32_t n, size_t) {
    Primitive(4);
    return n;
  }
  void Bytes(std::vector<int8_t>& v) {
    Primitive(4);
    size_ += v.size();
  }
  size_t size() const { return size_; }

 private:
  void Primitive(size_t n) { size_ = (size_ + n - 1) / n * n + n; }
  size_t size_ = 0;
};

// A keyless ROS 2 message type for Fast DDS 2.9 (the pre-2.10 TopicDataType interface).
template <class Message>
class RosType : public dds::TopicDataType {
 public:
  explicit RosType(const char* name) {
    setName(name);
    // Only a first guess: samples are variable-size (maps are MBs), so the readers use a
    // dynamic payload pool (see MakeReader) and each payload is sized from the data.
    m_typeSize = 64 * 1024;
    m_isGetKeyDefined = false;
    // No TypeObject to announce (it is hand-written): match by type name, as ROS 2 does.
    auto_fill_type_object(false);
    auto_fill_type_information(false);
  }

  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    Message& m = *static_cast<Message*>(data);
    const uint32_t needed = Size(m);
    payload->reserve(needed);
    FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->max_size);
    Cdr cdr(buffer, Cdr::LITTLE_ENDIANNESS, Cdr::DDS_CDR);
    payload->encapsulation = CDR_LE;
    try {
      cdr.serialize_encapsulation();
      CdrWriter w(cdr);
      Visit(w, m);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
    payload->length = static_cast<uint32_t>(cdr.getSerializedDataLength());
    return true;
  }

  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
    Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
    try {
      // Reads the encapsulation (CDR_LE or CDR_BE) and sets the byte order and the origin of
      // the alignment to the start of the body.
      cdr.read_encapsulation();
      CdrReader r(cdr, payload->length);
      Visit(r, *static_cast<Message*>(data));
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;  // truncated or corrupt: the sample is dropped
    }
    return true;
  }

  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return Size(*static_cast<Message*>(data)); };
  }

  void* createData() override { return new Message(); }
  void deleteData(void* data) override { delete static_cast<Message*>(data); }

  bool getKey(void*, rtps::InstanceHandle_t*, bool) override { return false; }

 private:
  static uint32_t Size(Message& m) {
    CdrSizer s;
    Visit(s, m);
    return static_cast<uint32_t>(4 + s.size());
  }
};

// --- Output ---------------------------------------------------------------------------------

std::string Json(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\', out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string Number(double v) {
  if (!std::isfinite(v)) return "null";  // JSON has no NaN; the test then sees a non-number
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void PrintTf(const TFMessage& m) {
  std::string line = "{\"tf\":[";
  for (size_t i = 0; i < m.transforms.size(); ++i) {
    const TransformStamped& t = m.transforms[i];
    line += (i ? "," : "") + std::string("{\"parent\":") + Json(t.header.frame_id) +
            ",\"child\":" + Json(t.child_frame_id) + ",\"x\":" + Number(t.translation.x) +
            ",\"y\":" + Number(t.translation.y) + ",\"qz\":" + Number(t.rotation.z) +
            ",\"qw\":" + Number(t.rotation.w) + "}";
  }
  std::printf("%s]}\n", line.c_str());
}

void PrintGrid(const OccupancyGrid& g) {
  // map_server's trinary reading of the percentages (nav2 thresholds 0.65 and 0.25).
  size_t occupied = 0, free = 0, unknown = 0;
  for (const int8_t v : g.data) {
    if (v < 0 || v > 100) {
      ++unknown;
    } else if (v >= 65) {
      ++occupied;
    } else if (v <= 25) {
      ++free;
    } else {
      ++unknown;
    }
  }
  std::printf(
      "{\"grid\":{\"frame_id\":%s,\"width\":%u,\"height\":%u,\"resolution\":%s,"
      "\"origin\":[%s,%s],\"cells\":%zu,\"occupied\":%zu,\"free\":%zu,\"unknown\":%zu}}\n",
      Json(g.header.frame_id).c_str(), g.width, g.height, Number(g.resolution).c_str(),
      Number(g.position.x).c_str(), Number(g.position.y).c_str(), g.data.size(), occupied, free,
      unknown);
}

// --- DDS ------------------------------------------------------------------------------------

// Logs discovery to stderr: the evidence that Fast DDS sees the Cyclone participants (vendor
// 01.10 is Eclipse Cyclone DDS) and matches their writers.
class Listener : public dds::DomainParticipantListener {
 public:
  void on_participant_discovery(dds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    const auto& vendor = info.info.m_VendorId;
    std::fprintf(stderr, "fastdds_ros_reader: discovered participant vendor %02x.%02x%s\n",
                 vendor[0], vendor[1],
                 vendor[0] == 0x01 && vendor[1] == 0x10 ? " (Eclipse Cyclone DDS)" : "");
  }
  void on_subscription_matched(dds::DataReader* reader,
                               const dds::SubscriptionMatchedStatus& status) override {
    std::fprintf(stderr, "fastdds_ros_reader: %s matched %d writer(s)\n",
                 reader->get_topicdescription()->get_name().c_str(), status.current_count);
  }
};

struct Flags {
  int domain = 0;
  std::string grid_topic = "rt/map_merged";
  double timeout_s = 30;
  size_t min_transforms = 1;
};

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr,
               "fastdds_ros_reader: %s\nusage: fastdds_ros_reader --domain N [--grid-topic T] "
               "[--timeout S] [--min-transforms K]\n",
               why.c_str());
  std::exit(2);
}

Flags Parse(int argc, char** argv) {
  Flags f;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) Usage(flag + " needs a value");
    const char* value = argv[i + 1];
    char* end = nullptr;
    if (flag == "--domain") {
      f.domain = static_cast<int>(std::strtol(value, &end, 10));
      if (*end || f.domain < 0 || f.domain > 232) Usage("--domain takes 0..232");
    } else if (flag == "--grid-topic") {
      f.grid_topic = value;
    } else if (flag == "--timeout") {
      f.timeout_s = std::strtod(value, &end);
      if (*end || !(f.timeout_s > 0)) Usage("--timeout takes seconds > 0");
    } else if (flag == "--min-transforms") {
      const long k = std::strtol(value, &end, 10);
      if (*end || k < 0) Usage("--min-transforms takes a count >= 0");
      f.min_transforms = static_cast<size_t>(k);
    } else {
      Usage("unknown flag " + flag);
    }
  }
  return f;
}

// Loopback only, no multicast, unicast discovery of the Cyclone processes of loopback.xml.
dds::DomainParticipantQos ParticipantQos(int domain) {
  dds::DomainParticipantQos qos;
  qos.name("fastdds_ros_reader");
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  // Maps arrive as bursts of 64 kB fragments; the kernel caps this at net.core.rmem_max.
  udp->receiveBufferSize = 4 * 1024 * 1024;
  qos.transport().user_transports.push_back(udp);
  qos.transport().use_builtin_transports = false;

  // Cyclone (ParticipantIndex auto, Peer 127.0.0.1) listens for discovery on the well-known
  // unicast port of its participant index, 7400 + 250 d + 10 + 2 i. Fast DDS's default peers
  // cover indexes 0..4 only, and a pipeline test runs more processes than that.
  const uint32_t base = 7400 + 250 * static_cast<uint32_t>(domain);
  auto& builtin = qos.wire_protocol().builtin;
  for (uint32_t index = 0; index <= 60; ++index) {
    rtps::Locator_t peer;
    rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    peer.port = base + 10 + 2 * index;
    builtin.initialPeersList.push_back(peer);
  }
  // Our own unicast locators on 127.0.0.1 and no multicast ones. Port 0 lets Fast DDS pick the
  // port of the first free participant index (those Cyclone holds are skipped), which is where
  // Cyclone's peer list looks for it.
  rtps::Locator_t local;
  rtps::IPLocator::setIPv4(local, 127, 0, 0, 1);
  local.port = 0;
  builtin.metatrafficUnicastLocatorList.push_back(local);
  qos.wire_protocol().default_unicast_locator_list.push_back(local);
  return qos;
}

dds::DataReaderQos ReaderQos() {
  dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
  // What tf_static and latched maps are published with: the last sample on joining.
  qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 1;
  qos.type_consistency().representation.m_value.clear();
  qos.type_consistency().representation.m_value.push_back(dds::XCDR_DATA_REPRESENTATION);
  qos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  qos.data_sharing().off();
  return qos;
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int Run(const Flags& f) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  Listener listener;
  dds::DomainParticipant* participant = factory->create_participant(
      f.domain, ParticipantQos(f.domain), &listener, dds::StatusMask::subscription_matched());
  if (participant == nullptr) {
    std::fprintf(stderr, "fastdds_ros_reader: cannot create the participant\n");
    return 2;
  }
  dds::TypeSupport tf_type(new RosType<TFMessage>("tf2_msgs::msg::dds_::TFMessage_"));
  dds::TypeSupport grid_type(new RosType<OccupancyGrid>("nav_msgs::msg::dds_::OccupancyGrid_"));
  dds::Subscriber* subscriber = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  dds::DataReader* tf_reader = nullptr;
  dds::DataReader* grid_reader = nullptr;
  if (subscriber != nullptr && tf_type.register_type(participant) == ReturnCode_t::RETCODE_OK &&
      grid_type.register_type(participant) == ReturnCode_t::RETCODE_OK) {
    dds::Topic* tf_topic =
        participant->create_topic("rt/tf_static", tf_type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    dds::Topic* grid_topic =
        participant->create_topic(f.grid_topic, grid_type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (tf_topic && grid_topic) {
      tf_reader = subscriber->create_datareader(tf_topic, ReaderQos());
      grid_reader = subscriber->create_datareader(grid_topic, ReaderQos());
    }
  }
  if (tf_reader == nullptr || grid_reader == nullptr) {
    std::fprintf(stderr, "fastdds_ros_reader: cannot create the readers\n");
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    return 2;
  }

  // tf_static holds one message per publisher with all its transforms: keep the newest, and
  // wait until it has enough (the fleet republishes as robots get placed).
  TFMessage tf;
  OccupancyGrid grid;
  bool have_grid = false;
  const double deadline = Now() + f.timeout_s;
  while (Now() < deadline && !(have_grid && tf.transforms.size() >= f.min_transforms)) {
    dds::SampleInfo info;
    TFMessage t;
    while (tf_reader->take_next_sample(&t, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) tf = std::move(t);
    }
    OccupancyGrid g;
    while (grid_reader->take_next_sample(&g, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) grid = std::move(g), have_grid = true;
    }
    tf_reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.05));
  }
  const bool done = have_grid && tf.transforms.size() >= f.min_transforms;
  if (!tf.transforms.empty()) PrintTf(tf);
  if (have_grid) PrintGrid(grid);
  std::fflush(stdout);
  if (!done) {
    std::fprintf(stderr, "fastdds_ros_reader: timed out with %zu transform(s) and %s grid\n",
                 tf.transforms.size(), have_grid ? "a" : "no");
  }
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  return done ? 0 : 1;
}

}  // namespace

// Under AddressSanitizer (scripts/test-sanitizers.sh): Debian's Fast DDS 2.9 allocates a
// statistics reader (StatisticsReaderImpl, 64 bytes) and deletes it through RTPSReader's sized
// delete (56 bytes) in delete_contained_entities(), a new-delete-type-mismatch inside
// libfastrtps, not in this program. That one check is off for this helper only (ASan reads
// these defaults before ASAN_OPTIONS); mapalign's own processes keep it.
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }

int main(int argc, char** argv) { return Run(Parse(argc, argv)); }
