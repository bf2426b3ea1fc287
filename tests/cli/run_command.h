// Runs the real `mapalign` binary and captures what it prints.
#pragma once

#include <string>
#include <vector>

#include "scratch_dir.h"

namespace mapalign::testing {

struct CommandResult {
  int exit_code = -1;  // -1 when killed by a signal (a crash)
  std::string out;
  std::string err;
};

// Runs `binary` (a path) with `args`, each passed as one word (no shell expansion).
CommandResult RunCommand(const std::string& binary, const std::vector<std::string>& args);
// RunCommand(MAPALIGN_BIN_DIR/mapalign, args).
CommandResult RunMapalign(const std::vector<std::string>& args);

// ScratchDir("cli_" + name): a fresh directory for one test's files, removed when the test
// ends unless it failed.
std::string TempDir(const std::string& name);

std::string ReadFile(const std::string& path);

}  // namespace mapalign::testing
