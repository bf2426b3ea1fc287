#include "scratch_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

namespace mapalign::testing {
namespace {

// Removes the directories of each test when it ends; GoogleTest owns it once appended.
class Remover : public ::testing::EmptyTestEventListener {
 public:
  void Add(const std::string& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool in_test = ::testing::UnitTest::GetInstance()->current_test_info() != nullptr;
    (in_test ? test_dirs_ : program_dirs_).push_back(dir);
  }
  void OnTestEnd(const ::testing::TestInfo& test) override {
    Release(&test_dirs_, test.result()->Failed());
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    Release(&test_dirs_, unit.Failed());
    Release(&program_dirs_, unit.Failed());
  }

 private:
  void Release(std::vector<std::string>* dirs, bool keep) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const std::string& dir : *dirs) {
      if (keep) {
        std::fprintf(stderr, "kept %s (the test failed)\n", dir.c_str());
      } else {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    }
    dirs->clear();
  }

  std::mutex mutex_;
  std::vector<std::string> test_dirs_, program_dirs_;
};

Remover& TheRemover() {
  // Appended on first use (not at static initialisation, which the linker may drop for a
  // static library's object) and before any test's end event can need it.
  static Remover* remover = [] {
    auto* r = new Remover;
    ::testing::UnitTest::GetInstance()->listeners().Append(r);
    return r;
  }();
  return *remover;
}

}  // namespace

std::string ScratchDir(const std::string& name) {
  static std::mutex mutex;
  static int counter = 0;
  int n;
  {
    std::lock_guard<std::mutex> lock(mutex);
    n = counter++;
  }
  const char* tmp = std::getenv("TMPDIR");
  const std::filesystem::path dir =
      std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
      ("mapalign_" + name + "_" + std::to_string(getpid()) + "_" + std::to_string(n));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  TheRemover().Add(dir.string());
  return dir.string();
}

}  // namespace mapalign::testing
