#include "report.h"

#include <crownlink/core/atomic_file.h>
#include <crownlink/design/design_report.h>

namespace crownlink::app {

json::Value build_report(const DesignSession& s, const ExportPaths& outputs) {
  json::Value r = design_report(s, outputs);
  json::Value h = json::Value::array();
  for (const auto& line : s.history()) h.push_back(line);
  r["history"] = std::move(h);
  r["generator"] = "crownlink (GUI)";
  return r;
}

void write_report(const DesignSession& session, const ExportPaths& outputs, const std::string& path) {
  write_file_atomically(path, json::dump(build_report(session, outputs)) + "\n");
}

}  // namespace crownlink::app
