// Shared by the libFuzzer targets: options small enough that one input runs in milliseconds
// (the limits are the loaders' own; only their values are lowered), and the error the code
// under test may throw for bad input. Anything else (a crash, a sanitizer report, another
// exception) is a finding.
#pragma once

#include <cstdint>
#include <string>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign::fuzz {

inline proto::AlignOptions SmallOptions() {
  proto::AlignOptions o = DefaultOptions();
  o.mutable_interpreter()->set_max_pixels(256 * 256);
  o.mutable_formats()->set_max_file_bytes(1 << 20);
  o.mutable_formats()->set_svg_max_side_px(256);
  o.mutable_formats()->set_svg_max_elements(2000);
  o.mutable_formats()->set_svg_max_segments(20000);
  return o;
}

// Runs `f`, swallowing mapalign::Error (refused input, the documented outcome).
template <class F>
void ExpectRefusalOrSuccess(F&& f) {
  try {
    f();
  } catch (const Error&) {
  }
}

}  // namespace mapalign::fuzz
