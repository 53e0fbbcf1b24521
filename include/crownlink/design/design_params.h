#pragma once
/// @file design_params.h
/// Every parameter of a design, with the paper's defaults, and their JSON form (the params file of
/// `crownlink-cli design --params`, the "params" of report.json and of session files).
#include <crownlink/core/json.h>
#include <crownlink/design/thickness.h>
#include <crownlink/frame/classification.h>

#include <array>
#include <string>
#include <vector>

namespace crownlink {

/// How the abutment follows a crown drag (paper Fig. 8).
enum class LinkageMode {
  None,          ///< Fig. 8b: q moves by the same D as Q (Δd = 0)
  Proportional,  ///< Fig. 8c: d = s ⊙ D (Eq. 4.6)
  Limited        ///< Fig. 8d: Eq. 4.6, then limited so the thickness at the drag stays in range (default)
};

/// The thickness loop after a drag (paper Sec. 4.2, Eq. 4.7).
enum class LoopVariant {
  Paper,     ///< abutment-side detection, Eq. 4.7 (sign corrected) through one 5x5x5 DMFFD, uniform smoothing
  CrownLink  ///< ours: crown-side exact detection, per-vertex correction field, shrink-free smoothing (default)
};

/// How the initial abutment is scaled (Sec. 3).
enum class InitialScaling {
  Paper,    ///< Eq. 3.1 as printed: each box extent shrinks by D in total (≈ D/2 per side)
  PerSide,  ///< each side moves in by ≈ D (s = 1 − D / distance of the side from O)
  Offset    ///< every vertex moves in by D along the smoothed normal field (default; docs/algorithms/lffd.md)
};

/// All design parameters (lengths in mm).
struct DesignParams {
  ThicknessRanges ranges;    ///< axial [1.0, 1.5], occlusal [1.5, 2.0]
  double margin_band = 1.0;  ///< vertices this close to the margin loop are reported apart
  /// Box-occlusal vertices whose normal is more than this from Z are axial (degrees; 180 = the paper's box
  /// alone, the default). Beyond the paper: see classification.h.
  double steep_occlusal_angle = 180.0;
  /// Vertices this close to the other region are reported apart, as the margin band is (mm; 0 = none,
  /// the default). Beyond the paper: see classification.h.
  double transition_band = 0.0;
  double cement_gap = 0.05;                      ///< inner crown = abutment offset outward by this
  double d_axial = 1.25;                         ///< Eq. 3.1, in (1.2, 1.3) in the paper
  double d_occlusion = 1.75;                     ///< Eq. 3.1, in (1.7, 1.8) in the paper
  int abutment_smoothing_iterations = 10;        ///< Eq. 3.3 passes on the initial abutment
  std::array<int, 3> crown_lattice{10, 10, 10};  ///< DMFFD cells for crown editing
  std::array<int, 3> local_lattice{5, 5, 5};     ///< DMFFD cells for the abutment's local adjustment
  LinkageMode linkage = LinkageMode::Limited;
  LoopVariant loop = LoopVariant::CrownLink;
  InitialScaling initial_scaling = InitialScaling::Offset;
  int max_iterations = 30;  ///< thickness loop iterations at most
  double max_abutment_reduction =
      1.0;  ///< the linkage limit: how far the abutment may retreat inside the initial one (mm)
  double brush_falloff_exponent = 2.0;  ///< weight = (1 − (r/R)²)^exponent inside a brush radius R
  /// Beyond the paper: keep the abutment seatable along the frame's Z (no undercut; its walls converging
  /// by insertion_taper), at the cost of a thicker crown below the height of contour (the axial maximum
  /// cannot hold there: docs/open-decisions.md section 3). Off by default (the paper's abutment).
  bool path_of_insertion = false;
  double insertion_taper = 0.0;  ///< degrees per wall, in [0, 15], with path_of_insertion

  /// @throws InputError naming the parameter and its allowed range.
  void validate() const;
};

/// JSON form: {"axial_range": [lo, hi], "occlusal_range": [...], "margin_band": .., "steep_occlusal_angle": ..,
/// "transition_band": .., "cement_gap": ..,
/// "d_axial": .., "d_occlusion": .., "smoothing_iterations": .., "crown_lattice": [l,m,n],
/// "local_lattice": [..], "linkage": "none"|"proportional"|"limited", "loop": "paper"|"crownlink",
/// "initial_scaling": "paper"|"per-side", "max_iterations": .., "max_abutment_reduction": ..,
/// "brush_falloff_exponent": .., "path_of_insertion": true|false, "insertion_taper": ..}.
json::Value params_to_json(const DesignParams& params);
/// Reads the members present over `base` (unknown keys are an InputError naming them); validates.
DesignParams params_from_json(const json::Value& v, const DesignParams& base = {},
                              const std::string& source = "params");
/// Reads a params file. @throws InputError.
DesignParams read_params_file(const std::string& path);

/// The parameters that cannot change the design under `params`' loop and initial scaling, by their JSON
/// keys, in params_to_json()'s order. With "loop": "crownlink" the abutment is placed from the crown and
/// the thickness ranges alone (docs/algorithms/lffd.md, "What the design depends on"), so "linkage" (it
/// sets only the estimate in the beyond-the-limit warning), "local_lattice" (the paper loop's DMFFD) and
/// "smoothing_iterations" never shape it, nor, with the offset initial abutment, "d_axial" and
/// "d_occlusion" (the paper's and the per-side initial abutments take the margin line, which the solve
/// keeps, from D). "insertion_taper" without "path_of_insertion". Measured as well as reasoned: for every
/// value tried, the standard designs of six teeth give byte-identical files on five and abutments within
/// 4e-11 mm on the bundled molar. Only validity checks read them then (D must fit the tooth's box). The
/// GUI greys these out; see params_without_effect_warning().
std::vector<std::string> params_without_effect(const DesignParams& params);

/// One warning naming the parameters of params_without_effect() that `params` sets away from their
/// defaults, with their values and why they change nothing (e.g. a params file written for the paper's
/// loop); empty when there are none.
std::string params_without_effect_warning(const DesignParams& params);

/// The classification options these parameters ask for (margin band, steep occlusal angle, transition band).
ClassifyOptions classify_options(const DesignParams& params);

const char* to_string(LinkageMode m);
const char* to_string(LoopVariant v);
const char* to_string(InitialScaling s);

}  // namespace crownlink
