// The DDS-free part of the messages: versions (FNV-1a 64), keys and the options' text form.
#include "mapalign/wire/messages.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <cstdio>
#include <cstring>
#include <string>

namespace mapalign::wire {

uint64_t ContentVersion(const MapImage& map) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](uint8_t b) {
    h ^= b;
    h *= 1099511628211ull;
  };
  for (int v : {map.width, map.height})
    for (int i = 0; i < 4; ++i) mix(static_cast<uint8_t>(v >> (8 * i)));
  for (uint8_t p : map.pixels) mix(p);
  // Raster maps hash as they always did; a drawing's segments are part of its content.
  for (const Segment& s : map.drawn_walls) {
    for (double v : {s.a.x, s.a.y, s.b.x, s.b.y}) {
      uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      for (int i = 0; i < 8; ++i) mix(static_cast<uint8_t>(bits >> (8 * i)));
    }
  }
  return h;
}

uint64_t InterpreterConfigVersion(const proto::InterpreterOptions& options) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(options, &text);
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

ArrangementKey ArrangementKeyOf(const Request& r, const proto::AlignOptions& options,
                                MapRole role) {
  const bool source = role == MapRole::kSource;
  return {source ? r.src_map_id : r.dst_map_id, source ? r.src_version : r.dst_version,
          InterpreterConfigVersion(MapReadingOptions(options.interpreter(), role))};
}

std::string ArrangementKey::ToString() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "@%016llx/%016llx", static_cast<unsigned long long>(version),
                static_cast<unsigned long long>(interpreter_config));
  return "'" + map_id + "'" + buf;
}

std::string OptionsToText(const proto::AlignOptions& options) {
  // proto3 prints no zero scalars; parsing into an EMPTY message restores them as zeros, so
  // the receiver gets exactly these options (doubles print round-trip exact).
  std::string text;
  google::protobuf::TextFormat::PrintToString(options, &text);
  return text;
}

namespace {
// The first parse error, as "line:column: message" (1-based).
class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (text.empty())
      text = std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  std::string text;
};

// Parses `text` into `out` (cleared first: fields it leaves out are zero), then validates
// `whole` (which holds `out`) as `where`; false with the reason, starting with `where`.
bool ParseAndValidate(const std::string& text, google::protobuf::Message* out,
                      const proto::AlignOptions& whole, const std::string& where,
                      std::string* why) {
  out->Clear();
  google::protobuf::TextFormat::Parser parser;
  FirstError errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, out)) {
    *why = where + ": not text-format " + out->GetDescriptor()->name() + ": " + errors.text;
    return false;
  }
  try {
    ValidateOptions(whole, where);
  } catch (const Error& e) {
    *why = e.what();
    return false;
  }
  return true;
}
}  // namespace

bool OptionsFromText(const std::string& text, proto::AlignOptions* out, std::string* why) {
  // No config at all: the pipeline's defaults (a client need not spell them out).
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    *out = DefaultOptions();
    return true;
  }
  proto::AlignOptions parsed;
  if (!ParseAndValidate(text, &parsed, parsed, "request config", why)) return false;
  *out = parsed;
  return true;
}

std::string RefinementToText(const proto::RefinementOptions& options) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(options, &text);
  return text;
}

bool RefinementFromText(const std::string& text, proto::RefinementOptions* out, std::string* why) {
  proto::AlignOptions whole = DefaultOptions();
  if (!ParseAndValidate(text, whole.mutable_refinement(), whole, "refinement options", why)) {
    return false;
  }
  *out = whole.refinement();
  return true;
}

}  // namespace mapalign::wire
