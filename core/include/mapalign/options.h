// Configuration: the options protobuf of every stage, its defaults and its loading.
#pragma once

#include <string>

#include "mapalign.pb.h"

namespace mapalign {

// The defaults of method-notes.md plus our deviations; configs/default.textproto spells out
// the same values (a test keeps the two equal).
proto::AlignOptions DefaultOptions();

// Reads a text-format config over the defaults. Throws Error(kConfig) naming
// file:line:column for syntax errors and unknown fields, and the field for bad values.
proto::AlignOptions LoadOptions(const std::string& path);

// Throws Error(kConfig) naming the first out-of-range field; `where` prefixes the message.
void ValidateOptions(const proto::AlignOptions& options, const std::string& where);

// Which map of a pair.
enum class MapRole { kSource, kDestination };

// The options one map of a pair is read with: the pair's downsampling times that map's own
// pooling (interpreter.source_pooling / destination_pooling), and both pooling fields cleared.
// Its arrangement is made with them, so they are its key on the wire too. A map pooled no
// further than its pair (pooling 0 or 1) gets the pair's downsampling as it is, so its key does
// not depend on how the other map is read. Here rather than in the interpreter: every node
// keys arrangements with it.
proto::InterpreterOptions MapReadingOptions(const proto::InterpreterOptions& pair, MapRole role);

}  // namespace mapalign
