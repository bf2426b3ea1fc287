// JSON of the samples on the pipeline's topics and of the ROS 2 messages the fleet uses, for
// `mapalign echo`, `results` and `status`: decoded with the generated types (idl/), checked
// with wire/convert.h's FromWire, written with result_json.h. Large fields (pixels, faces,
// hypotheses, configs) are summarized as their size and an FNV-1a 64 hash unless `full`.
#pragma once

#include <string>

#include "mapalign/wire/convert.h"

namespace mapalign::cli {

// A sample decoder: the type's descriptor and its JSON (one line). A sample that fails
// FromWire is still shown, with "invalid": why.
struct SampleDecoder {
  const dds_topic_descriptor_t* descriptor;
  std::string (*json)(const void* sample, bool full);
};

// The decoder of a DDS type name (ours, nav_msgs OccupancyGrid, tf2_msgs TFMessage), or null.
const SampleDecoder* DecoderForType(const std::string& type_name);
// The type our topics carry ("mapalign/maps" -> "mapalign::wire::MapSample"), or "".
std::string TypeOfPipelineTopic(const std::string& topic);

// What `mapalign results` prints per placement.
std::string PlacementJson(const wire::PlacementRecord& p);
// A node's status, as `mapalign status --json` prints it.
std::string NodeStatusJson(const wire::NodeStatusRecord& s);

// FNV-1a 64 of bytes, as 16 hex digits.
std::string HashHex(const void* data, size_t size);
std::string Hex64(uint64_t v);

// Re-indents one-line JSON for people (2 spaces per level; short arrays of numbers stay on
// one line).
std::string PrettyJson(const std::string& json);

}  // namespace mapalign::cli
