// SVG text -> LoadSvg (pugixml, then mapalign's own path, transform, style and raster code).
#include <cstdint>
#include <string>

#include "fuzz_common.h"
#include "mapalign/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const mapalign::proto::AlignOptions options = mapalign::fuzz::SmallOptions();
  const std::string text(reinterpret_cast<const char*>(data), size);
  mapalign::fuzz::ExpectRefusalOrSuccess([&] {
    const mapalign::LoadedMap m =
        mapalign::LoadSvg("fuzz.svg", text, options.formats(), options.interpreter().max_pixels());
    if (m.image.pixels.size() != size_t(m.image.width) * m.image.height) __builtin_trap();
  });
  return 0;
}
