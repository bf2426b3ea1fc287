// A test fixture with a fresh directory per test and a way to write files into it.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "scratch_dir.h"

namespace mapalign::testing {

class FileTest : public ::testing::Test {
 protected:
  // Removed when the test ends, unless it failed.
  void SetUp() override { dir_ = ScratchDir("formats"); }

  std::string Write(const std::string& name, const std::string& bytes) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  std::filesystem::path dir_;
};

}  // namespace mapalign::testing
