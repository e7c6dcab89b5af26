// The learned model (.pnml, learn.hpp / model_file.hpp) as the bake's BreathingModelView: the
// adapter between `pneuma-bake learn` and `pneuma-bake bake`.
#pragma once

#include <string>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Fills `out` from `model`:
// - the template mesh, parts, torso regions and anchor;
// - gradients[m] = G_m, and displacement[m] = U_m = the displacement Poisson solve of G_m on
//   the template (= Poisson(I + G_m) - Poisson(I), paper eq. 4 with D = I and no pose: the
//   Poisson step is linear in the matrices), with the hands, feet and head held still like the
//   bake's exact path (BakeOptions::hold_extremities);
// - the table's intercepts w(s, 0) are kept; the bake calibrates from the slope in v only
//   (docs/characters.md, "Calibration"), so the character's rest shape is v = 0;
// - the weight table, copied (both use the .pnb CUBIC_S_LINEAR_V layout);
// - the breathing pose E(g, v): the model's per-part rotations (world frame, relative to the
//   template) become per-joint rotations relative to the parent part, by the small-angle
//   difference r_joint = r_part - r_parent (breathing rotations are a few degrees), on the
//   canonical joint that drives each part (l_upper_arm -> shoulder_l, abdomen -> spine, ...).
//   Parts with names outside the project's 19-part convention are left without pose.
// `name` (usually the .pnml path) names the model in errors and the bake report.
Status model_view_from_learned(const LearnedModel& model, const std::string& name, BreathingModelView& out);

// Reads a .pnml file and adapts it (read_model + model_view_from_learned).
Status load_model_view(const std::string& path, BreathingModelView& out);

}  // namespace pneuma::baker
