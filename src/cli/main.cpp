// crownlink-cli: the command-line front end of crownlink_core. Verbs register themselves (see
// command_registry.h); main only dispatches and maps exceptions to exit codes.
#include <crownlink/core/allocator.h>
#include <crownlink/core/exceptions.h>

#include <algorithm>
#include <iostream>

#include "command_registry.h"

namespace crownlink::cli {
std::vector<Command>& command_registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace crownlink::cli

namespace {
void print_usage(std::ostream& out) {
  using crownlink::cli::command_registry;
  auto commands = command_registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  out << "usage: crownlink-cli VERB [ARGS]\n\nverbs:\n";
  for (const auto& c : commands) out << "  " << c.usage << "\n      " << c.summary << "\n";
  out << "\nexit codes: 0 ok, 2 bad input or parameters, 3 thickness out of range, 1 anything else\n";
}
}  // namespace

int main(int argc, char** argv) {
  using namespace crownlink::cli;
  crownlink::keep_freed_memory();  // the design loop reuses large arrays every update
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    print_usage(std::cerr);
    return kBadInput;
  }
  if (args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    print_usage(std::cout);
    return kOk;
  }
  const auto& commands = command_registry();
  const auto it = std::find_if(commands.begin(), commands.end(), [&](const Command& c) { return c.name == args[0]; });
  if (it == commands.end()) {
    std::cerr << "crownlink-cli: unknown verb '" << args[0] << "' (try crownlink-cli help)\n";
    return kBadInput;
  }
  try {
    return it->run(std::vector<std::string>(args.begin() + 1, args.end()));
  } catch (const crownlink::InputError& e) {
    std::cerr << "crownlink-cli " << it->name << ": " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "crownlink-cli " << it->name << ": error: " << e.what() << "\n";
    return kFailure;
  }
}
