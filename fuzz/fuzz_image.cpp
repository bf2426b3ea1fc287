// PNG/PGM/JPEG bytes -> the header check and decoder every map file goes through -> gray.
#include <cstdint>
#include <vector>

#include "../formats/src/formats_internal.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const mapalign::proto::AlignOptions options = mapalign::fuzz::SmallOptions();
  const std::vector<uint8_t> bytes(data, data + size);
  if (!mapalign::LooksLikeImage(bytes)) return 0;
  mapalign::fuzz::ExpectRefusalOrSuccess([&] {
    const mapalign::MapImage gray =
        mapalign::ToGray(mapalign::internal::DecodeImageWithinLimits("fuzz", bytes, options));
    if (gray.pixels.size() != size_t(gray.width) * gray.height) __builtin_trap();
  });
  return 0;
}
