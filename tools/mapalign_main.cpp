// `mapalign`: a thin dispatcher. Each subcommand is a cmd_*.cpp registered in subcommand.h;
// this file only parses the command line and maps errors to exit codes.
#include <cstdio>
#include <exception>
#include <string>

#include "mapalign/wire/status.h"
#include "subcommand.h"

int main(int argc, char** argv) {
  namespace cli = mapalign::cli;
  mapalign::ReuseFreedMemory();
  CLI::App app{"mapalign: align 2D building maps by region decomposition"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mapalign " + mapalign::wire::Version());
  // --help shows every option's default (subcommands inherit this).
  app.option_defaults()->always_capture_default();
  cli::Runner chosen;
  for (const cli::Subcommand& sub : cli::Registered()) {
    CLI::App* cmd = app.add_subcommand(sub.name, sub.description);
    cli::Runner runner = sub.setup(cmd);
    cmd->callback([&chosen, runner] { chosen = runner; });
  }
  // An unknown command is named as such (CLI11 would only say a subcommand is required).
  if (argc >= 2 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const cli::Subcommand& sub : cli::Registered()) {
      found = found || sub.name == argv[1];
      known += (known.empty() ? "" : ", ") + sub.name;
    }
    if (!found) {
      std::fprintf(stderr, "mapalign: unknown command '%s' (commands: %s; mapalign --help)\n",
                   argv[1], known.c_str());
      return cli::kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
  } catch (const CLI::ParseError& e) {
    // Every error line starts with "mapalign: " (usage errors too).
    std::fprintf(stderr, "mapalign: %s (mapalign %s--help)\n", e.what(),
                 argc >= 2 && argv[1][0] != '-' ? (std::string(argv[1]) + " ").c_str() : "");
    return cli::kExitUsage;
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
