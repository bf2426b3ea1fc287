// `mapalign`: a thin dispatcher. Each subcommand is a cmd_*.cpp registered in subcommand.h;
// this file only parses the command line and maps errors to exit codes.
#include <cstdio>
#include <exception>
#include <string>

#include "subcommand.h"

int main(int argc, char** argv) {
  namespace cli = mapalign::cli;
  mapalign::ReuseFreedMemory();
  CLI::App app{"mapalign: align 2D building maps by region decomposition"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mapalign 0.1");
  cli::Runner chosen;
  for (const cli::Subcommand& sub : cli::Registered()) {
    CLI::App* cmd = app.add_subcommand(sub.name, sub.description);
    cli::Runner runner = sub.setup(cmd);
    cmd->callback([&chosen, runner] { chosen = runner; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitUsage;
  }
  try {
    return chosen ? chosen() : cli::kExitUsage;
  } catch (const mapalign::Error& e) {
    std::string line = e.what();  // one line, whatever the message holds
    for (char& c : line) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    std::fprintf(stderr, "mapalign: %s\n", line.c_str());
    return cli::ExitCodeFor(e.kind());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mapalign: internal error: %s\n", e.what());
    return cli::kExitInternal;
  }
}
