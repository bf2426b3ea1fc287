// ROS map_server YAML text -> LoadRosMapYaml. The YAML's relative image names resolve in a
// scratch directory holding map.pgm (a valid 16x16 map), so that the seeds reach the decoder.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_common.h"
#include "mapalign/formats.h"

namespace {
// Made once per process; removed when the fuzzer exits normally (-runs, -max_total_time). A
// crash leaves it, with the fuzz.yaml of the input that crashed.
char scratch_dir[] = "/tmp/mapalign_fuzz_yaml_XXXXXX";

void RemoveScratchDir() {
  std::error_code ignored;
  std::filesystem::remove_all(scratch_dir, ignored);
}

std::string ScratchDir() {
  if (!mkdtemp(scratch_dir)) abort();
  std::atexit(RemoveScratchDir);
  std::ofstream pgm(std::string(scratch_dir) + "/map.pgm", std::ios::binary);
  pgm << "P5\n16 16\n255\n" << std::string(16 * 16, '\xfe');
  return scratch_dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const mapalign::proto::AlignOptions options = mapalign::fuzz::SmallOptions();
  static const std::string path = ScratchDir() + "/fuzz.yaml";
  const std::string text(reinterpret_cast<const char*>(data), size);
  mapalign::fuzz::ExpectRefusalOrSuccess(
      [&] { (void)mapalign::LoadRosMapYaml(path, text, options); });
  return 0;
}
