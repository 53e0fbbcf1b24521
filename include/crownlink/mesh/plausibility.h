#pragma once
/// @file plausibility.h
/// Is a mesh one tooth crown in millimetres, open at its margin? The check every design starts with
/// (DesignSession::load_tooth, so the CLI's design verb and the GUI's open both run it; `crownlink-cli
/// info` prints its verdict). A mesh that fails is refused with one message that says what was found and
/// what to do: a model in metres, inches, centimetres or micrometres (its size, the factor to scale by),
/// a full arch or several teeth, a scan with holes (several boundary loops), a closed mesh without a
/// margin. The reader (mesh_io.h) has already welded, repaired and oriented the mesh outward.
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>

namespace crownlink {

/// What counts as one tooth.
struct PlausibilityOptions {
  double min_diagonal_mm = 4.0;       ///< bounding-box diagonal of the smallest tooth crown accepted
  double max_diagonal_mm = 40.0;      ///< of the largest (the library teeth are 15 to 20 mm)
  double typical_diagonal_mm = 17.0;  ///< the size a unit guess aims for (log scale)
  bool require_margin = true;         ///< refuse a closed mesh (no boundary loop, hence no margin)
  bool require_one_loop = true;       ///< refuse more than one boundary loop (holes besides the margin)
};

/// The reason a mesh with these facts is not one tooth crown in mm, or "" when it is. `name` (the file
/// name) starts the message.
[[nodiscard]] std::string tooth_plausibility_problem(const MeshFacts& facts, const std::string& name,
                                                     const PlausibilityOptions& options = {});

/// Same, computing the facts (O(F log F)).
[[nodiscard]] std::string tooth_plausibility_problem(const TriMesh& mesh, const std::string& name,
                                                     const PlausibilityOptions& options = {});

/// @throws InputError with tooth_plausibility_problem's message when it is not empty.
void require_plausible_tooth(const TriMesh& mesh, const std::string& name, const PlausibilityOptions& options = {});

}  // namespace crownlink
