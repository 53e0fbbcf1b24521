// crownlink-edit-sweep FILE...: how well the design engine does on these crowns over many states, for
// judging a change to the thickness solve (docs/algorithms/lffd.md, "Exact rays").
//
// The solve's outcome moves by about a hundred too-thick vertices per edit, either way, with any change
// to where a ray lands, so one design per tooth says little about a change. This sums over 16 states per
// crown: the generated abutment, then 15 single edits, each undone before the next (landmarks A, B, C, D
// and the highest occlusal vertex, -0.4, +0.4 and +0.8 mm along the normal). Per crown and in total: the
// judged crown vertices too thick and too thin, the states whose abutment crosses itself, and the
// abutment faces turned over against their crown face (folds: the normal of abutment face f points
// against crown face f's, the solve's untangling works on them). Landmarks automatic, as `design --auto`.
// Exit 2 when a crown cannot be read or designed.
#include <crownlink/core/allocator.h>
#include <crownlink/design/design_session.h>
#include <crownlink/design/edits.h>
#include <crownlink/design/thickness_solve.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

using namespace crownlink;

namespace {

struct Tally {
  long too_thick = 0, too_thin = 0, crossing_states = 0, turned_faces = 0, states = 0;
  void add(const Tally& o) {
    too_thick += o.too_thick;
    too_thin += o.too_thin;
    crossing_states += o.crossing_states;
    turned_faces += o.turned_faces;
    states += o.states;
  }
};

Tally sweep(const std::string& path) {
  DesignSession s;
  s.load_tooth(path);
  s.auto_landmarks();
  s.generate_abutment();
  Tally t;
  auto count = [&] {
    const ThicknessReport r = s.thickness_report();
    t.too_thick += r.axial.above + r.occlusal.above;
    t.too_thin += r.axial.below + r.occlusal.below;
    bool crossing = false;
    for (const std::string& w : s.warnings())
      crossing = crossing || w.find("passes through itself") != std::string::npos;
    t.crossing_states += crossing ? 1 : 0;
    t.turned_faces += count_turned_faces(s.crown().vertices, s.abutment().vertices, s.abutment().faces);
    ++t.states;
  };
  count();
  for (const char at : {'A', 'B', 'C', 'D', 'O'})
    for (const double amount : {-0.4, 0.4, 0.8}) {
      Edit e;
      if (at == 'O') {
        e.anchor = Edit::Anchor::Occlusal;
      } else {
        e.anchor = Edit::Anchor::Landmark;
        e.landmark = at;
      }
      e.normal = amount;
      s.apply_edit(e);
      count();
      s.undo();
    }
  return t;
}

void print(const char* name, const Tally& t, double seconds) {
  std::printf("%-48s %2ld states: too thick %7ld  too thin %5ld  crossing %2ld states  turned faces %6ld  %.1f s\n",
              name, t.states, t.too_thick, t.too_thin, t.crossing_states, t.turned_faces, seconds);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: crownlink-edit-sweep FILE... (STL/PLY/OBJ crowns, mm)\n");
    return 2;
  }
  keep_freed_memory();  // as the CLI: the loop reuses large arrays every edit
  int status = 0;
  Tally total;
  double total_s = 0;
  for (int a = 1; a < argc; ++a) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      const Tally t = sweep(argv[a]);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      print(argv[a], t, seconds);
      total.add(t);
      total_s += seconds;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[a], e.what());
      status = 2;
    }
  }
  if (argc > 2) print("total", total, total_s);
  return status;
}
