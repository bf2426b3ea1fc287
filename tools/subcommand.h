// How subcommands plug into the `mapalign` CLI. A subcommand lives in its own cmd_*.cpp, listed
// in tools/CMakeLists.txt, and registers itself at static-initialization time:
//
//   namespace {
//   mapalign::cli::Runner SetupFoo(CLI::App* cmd) {
//     auto flags = std::make_shared<FooFlags>();
//     cmd->add_option("MAP", flags->map, "...")->required();
//     return [flags] { ...; return mapalign::cli::kExitOk; };
//   }
//   MAPALIGN_REGISTER_SUBCOMMAND(foo, "one-line description", SetupFoo);
//   }  // namespace
//
// The runner returns the exit code; a thrown mapalign::Error becomes one line on stderr and
// the exit code of its kind (ExitCodeFor), so subcommands need not catch it.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign::cli {

// Exit codes of every subcommand (README "Exit codes").
constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitUsage = 2;  // usage or configuration error
constexpr int kExitInput = 3;  // unreadable or invalid input
constexpr int kExitNoAlignment = 4;

int ExitCodeFor(Error::Kind kind);

// The help of --secure DIR, taken by every command that talks DDS (README "Security").
constexpr const char* kSecureHelp =
    "DDS Security: the credentials directory (configs/secure/make-test-credentials.sh); this "
    "command uses DIR/client/ (or DIR itself when it holds cert.pem). Default: the config's "
    "security.dir, else off";

using Runner = std::function<int()>;
using Setup = Runner (*)(CLI::App* cmd);

struct Subcommand {
  std::string name;
  std::string description;
  Setup setup;
};

// Adds a subcommand to the registry; returns true so that it can initialize a static.
bool Register(const Subcommand& subcommand);
// Every registered subcommand, sorted by name.
std::vector<Subcommand> Registered();

// Shared by subcommands: DefaultOptions() or LoadOptions(config_path) when it is not empty,
// then `threads` (when >= 0) overrides scorer.threads; validated.
proto::AlignOptions LoadConfig(const std::string& config_path, int threads);

// Writes `text` to `path`, throwing Error(kInput) naming the file when it cannot.
void WriteTextFile(const std::string& path, const std::string& text);

}  // namespace mapalign::cli

#define MAPALIGN_REGISTER_SUBCOMMAND(name, description, setup)    \
  [[maybe_unused]] static const bool mapalign_registered_##name = \
      ::mapalign::cli::Register(::mapalign::cli::Subcommand{#name, description, setup})
