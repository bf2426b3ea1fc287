// Internal to the formats library: reading files within limits, shared by the loaders.
#pragma once

#include <string>
#include <vector>

#include "mapalign/formats.h"
#include "mapalign/image_io.h"

namespace mapalign::internal {

[[noreturn]] void FailInput(const std::string& path, const std::string& problem);

// The whole file, refused when missing, a directory, empty or larger than `max_bytes`.
std::vector<uint8_t> ReadFileBytes(const std::string& path, uint64_t max_bytes);

// A PNG/PNM's samples, its declared size checked against the limits before decoding.
ImageSamples DecodeImageWithinLimits(const std::string& path, const std::vector<uint8_t>& bytes,
                                     const proto::AlignOptions& options);

}  // namespace mapalign::internal
