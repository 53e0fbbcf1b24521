#pragma once
// Each verb of crownlink-cli lives in its own cmd_<verb>.cpp and registers itself here, so that verbs can
// be added without touching main.cpp. Exit codes (DESIGN.md): 0 ok, 2 bad input, 3 thickness out of
// range, 1 anything else.
#include <functional>
#include <string>
#include <vector>

namespace crownlink::cli {

enum ExitCode { kOk = 0, kFailure = 1, kBadInput = 2, kOutOfRange = 3 };

struct Command {
  std::string name;
  std::string usage;                                             // e.g. "info FILE [--json]"
  std::string summary;                                           // one line
  std::function<int(const std::vector<std::string>& args)> run;  // args after the verb
};

std::vector<Command>& command_registry();

/// Static registration helper: `static const RegisterCommand reg{{"info", "...", "...", run_info}};`
struct RegisterCommand {
  explicit RegisterCommand(Command c) { command_registry().push_back(std::move(c)); }
};

}  // namespace crownlink::cli
