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

}  // namespace mapalign
