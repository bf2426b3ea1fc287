// `mapalign results`: the fleet's latest placement per robot as JSON lines; --follow prints
// every change as it happens.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "result_json.h"
#include "subcommand.h"
#include "wire_json.h"

namespace mapalign::cli {
namespace {

struct ResultsFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  int domain = 0;
  bool follow = false;
  double wait_s = 2;
  int count = 0;
};

int RunResults(const ResultsFlags& f) {
  wire::InstallStopHandler();
  wire::EnableSecurity(f.secure, "client");
  wire::Participant participant(f.domain);
  wire::Topic topic(participant, &mapalign_wire_PlacementSample_desc, wire::kPlacementsTopic);
  wire::Reader reader(topic);
  wire::WaitSet waitset(participant);
  waitset.Attach(reader);
  std::map<std::string, wire::PlacementRecord> latest;
  int printed = 0;
  const double end_ms = wire::NowMs() + f.wait_s * 1000;
  while (!wire::StopRequested() && (f.follow || wire::NowMs() < end_ms)) {
    waitset.Wait(50);
    reader.TakeEach<mapalign_wire_PlacementSample>([&](const auto& s, const auto& info) {
      if (!info.valid_data) return;
      wire::PlacementRecord p;
      std::string why;
      if (!wire::FromWire(s, wire::Limits(), &p, &why))
        return wire::Drop(wire::kPlacementsTopic, why);
      if (f.follow) {
        std::printf("%s\n", PlacementJson(p).c_str());
        std::fflush(stdout);
        ++printed;
      }
      latest[p.robot] = std::move(p);
    });
    if (f.follow && f.count > 0 && printed >= f.count) break;
  }
  if (!f.follow) {
    for (const auto& [robot, p] : latest) std::printf("%s\n", PlacementJson(p).c_str());
  }
  return kExitOk;
}

Runner SetupResults(CLI::App* cmd) {
  auto f = std::make_shared<ResultsFlags>();
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_flag("--follow", f->follow, "print every placement as it changes, until Ctrl-C");
  cmd->add_option("--wait", f->wait_s, "without --follow: seconds to collect (2)");
  cmd->add_option("--count", f->count, "with --follow: stop after this many lines");
  return [f] { return RunResults(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(results, "print the fleet's latest placement per robot", SetupResults);

}  // namespace mapalign::cli
