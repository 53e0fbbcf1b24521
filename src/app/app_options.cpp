#include "app_options.h"

#include <algorithm>
#include <charconv>
#include <iterator>
#include <string_view>

namespace crownlink::app {

const char* usage() {
  return "usage: crownlink [FILE] [--landmarks L.json | --auto] [--session S] [--screenshot PNG]\n"
         "                 [--params P.json] [--export-dir DIR] [--status-file F] [--stats F.json] [--size WxH]\n"
         "                 [--view V] [--show LIST] [--until frame|abutment] [--view-only]\n"
         "\n"
         "  FILE               tooth mesh (STL/PLY/OBJ, mm); default: the bundled molar assets/teeth/molar-16.stl\n"
         "  --landmarks L.json click points for A (buccal bump), B (lingual bump), C (mesial), D (distal)\n"
         "  --auto             find the four landmarks automatically\n"
         "  --session S        open a saved design session\n"
         "  --params P.json    design parameters to use (the params file of crownlink-cli design --params)\n"
         "  --screenshot PNG   design the tooth (frame, abutment, thickness loop), render the design view\n"
         "                     with heatmap and panels, save it as PNG and exit\n"
         "  --export-dir DIR   Ctrl+E exports into DIR without asking\n"
         "  --status-file F    keep one line describing the design state in F (for scripts and tests)\n"
         "  --stats F.json     write frame-time statistics (also during drags) to F.json on exit\n"
         "  --size WxH         window size (default 1280x800)\n"
         "  --view V           camera once the frame exists: occlusal, buccal, lingual, mesial, distal or\n"
         "                     oblique (default: a 3/4 view from the buccal side)\n"
         "  --show LIST        what the view shows, comma-separated: plain|classes|heatmap (colouring), axes,\n"
         "                     box, landmarks, labels (A-D and X, Y, Z), lattice, abutment, wireframe, translucent,\n"
         "                     undercuts (the abutment by undercut depth, through a translucent crown),\n"
         "                     section (a buccolingual section through the frame's origin)\n"
         "  --until STEP       how far --screenshot designs: frame (landmarks, frame, classes) or abutment (default)\n"
         "  --view-only        the 3D view fills the window, with a small legend (for figures)\n";
}

std::optional<AppOptions> parse_options(int argc, char** argv, std::string& error) {
  AppOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](std::string& out) -> bool {
      if (i + 1 >= argc) {
        error = std::string(a) + " needs a value";
        return false;
      }
      out = argv[++i];
      return true;
    };
    if (a == "-h" || a == "--help") {
      o.help = true;
    } else if (a == "--landmarks") {
      if (!value(o.landmarks)) return std::nullopt;
    } else if (a == "--auto") {
      o.auto_landmarks = true;
    } else if (a == "--session") {
      if (!value(o.session)) return std::nullopt;
    } else if (a == "--params") {
      if (!value(o.params)) return std::nullopt;
    } else if (a == "--screenshot") {
      if (!value(o.screenshot)) return std::nullopt;
    } else if (a == "--export-dir") {
      if (!value(o.export_dir)) return std::nullopt;
    } else if (a == "--status-file") {
      if (!value(o.status_file)) return std::nullopt;
    } else if (a == "--stats") {
      if (!value(o.stats_file)) return std::nullopt;
    } else if (a == "--view") {
      if (!value(o.start_view)) return std::nullopt;
      static const char* kViews[] = {"occlusal", "buccal", "lingual", "mesial", "distal", "oblique"};
      if (std::none_of(std::begin(kViews), std::end(kViews), [&](const char* v) { return o.start_view == v; })) {
        error = "--view must be occlusal, buccal, lingual, mesial, distal or oblique, not \"" + o.start_view + "\"";
        return std::nullopt;
      }
    } else if (a == "--show") {
      std::string list;
      if (!value(list)) return std::nullopt;
      o.show.clear();
      std::size_t start = 0;
      while (start <= list.size()) {
        const std::size_t comma = std::min(list.find(',', start), list.size());
        const std::string item = list.substr(start, comma - start);
        if (std::none_of(std::begin(kShowItems), std::end(kShowItems), [&](const char* k) { return item == k; })) {
          error = "--show: unknown item \"" + item +
                  "\" (use plain, classes, heatmap, axes, box, landmarks, labels, lattice, abutment, wireframe, "
                  "translucent, undercuts, section)";
          return std::nullopt;
        }
        o.show.push_back(item);
        start = comma + 1;
      }
    } else if (a == "--until") {
      if (!value(o.until)) return std::nullopt;
      if (o.until != "frame" && o.until != "abutment") {
        error = "--until must be frame or abutment, not \"" + o.until + "\"";
        return std::nullopt;
      }
    } else if (a == "--view-only") {
      o.view_only = true;
    } else if (a == "--size") {
      std::string s;
      if (!value(s)) return std::nullopt;
      // Both parts whole numbers ("1280x800"; not "1280x800px", which atoi would take).
      auto whole = [](std::string_view t) {
        int v = 0;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        return ec == std::errc() && end == t.data() + t.size() ? v : 0;
      };
      const auto x = s.find('x');
      const int w = x == std::string::npos ? 0 : whole(std::string_view(s).substr(0, x));
      const int h = x == std::string::npos ? 0 : whole(std::string_view(s).substr(x + 1));
      if (w < 640 || h < 480 || w > 16384 || h > 16384) {
        error = "--size must be WxH with W >= 640 and H >= 480, not \"" + s + "\"";
        return std::nullopt;
      }
      o.width = w;
      o.height = h;
    } else if (!a.empty() && a[0] == '-') {
      error = "unknown option " + std::string(a);
      return std::nullopt;
    } else if (o.file.empty()) {
      o.file = std::string(a);
    } else {
      error = "more than one FILE given (" + o.file + ", " + std::string(a) + ")";
      return std::nullopt;
    }
  }
  if (!o.landmarks.empty() && o.auto_landmarks) {
    error = "give either --landmarks or --auto, not both";
    return std::nullopt;
  }
  if (!o.session.empty() && !o.file.empty()) {
    error = "give either FILE or --session, not both";
    return std::nullopt;
  }
  return o;
}

std::string asset_teeth_dir() {
#ifdef CROWNLINK_ASSET_DIR
  return std::string(CROWNLINK_ASSET_DIR) + "/teeth";
#else
  return "assets/teeth";
#endif
}

std::string default_tooth_path() {
  return asset_teeth_dir() + "/molar-16.stl";
}

}  // namespace crownlink::app
