// crownlink: the technician's application (GUI). See docs/user-guide.md.
#include <crownlink/core/allocator.h>

#include <cstdio>
#include <exception>

#include "app.h"
#include "app_options.h"

int main(int argc, char** argv) {
  crownlink::keep_freed_memory();  // the design loop reuses large arrays every update
  std::string error;
  const auto options = crownlink::app::parse_options(argc, argv, error);
  if (!options) {
    std::fprintf(stderr, "crownlink: %s\n%s", error.c_str(), crownlink::app::usage());
    return 2;
  }
  if (options->help) {
    std::fputs(crownlink::app::usage(), stdout);
    return 0;
  }
  try {
    crownlink::app::App app(*options);
    return app.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crownlink: %s\n", e.what());
    return 1;
  }
}
