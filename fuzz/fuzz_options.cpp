// Config text -> OptionsFromText (a request's or a batch's options: text format, then
// ValidateOptions). What it accepts must pass ValidateOptions again and survive a round trip.
#include <cstdint>
#include <string>

#include "fuzz_common.h"
#include "mapalign/wire/messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mapalign::proto::AlignOptions options;
  std::string why;
  if (!mapalign::wire::OptionsFromText(text, &options, &why)) {
    if (why.empty()) __builtin_trap();  // a refusal always says why
    return 0;
  }
  mapalign::ValidateOptions(options, "fuzz");  // throws (a finding) if it let a bad one through
  mapalign::proto::AlignOptions back;
  if (!mapalign::wire::OptionsFromText(mapalign::wire::OptionsToText(options), &back, &why))
    __builtin_trap();
  return 0;
}
