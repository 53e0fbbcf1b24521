#pragma once
/// @file report.h
/// report.json of an export from the GUI: the same layout as `crownlink-cli design --report`
/// (DESIGN.md), built from the session.
#include <crownlink/core/json.h>
#include <crownlink/design/design_session.h>

#include <string>

namespace crownlink::app {

/// The report of the session's current design and the files just exported.
json::Value build_report(const DesignSession& session, const ExportPaths& outputs);

/// build_report written atomically to `path`. @throws IoError.
void write_report(const DesignSession& session, const ExportPaths& outputs, const std::string& path);

}  // namespace crownlink::app
