// The learned breathing model (.pnml, docs/format.md "Learned model"): what `pneuma-bake learn`
// writes and `bake` / `reconstruct` read. Plain data plus a writer and a fully validating reader.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"
#include "pneuma/baker/template_mesh.hpp"
#include "pneuma/format.h"

namespace pneuma::baker {

struct LearnedModel {
    TemplateMesh mesh;  // anchor resolved
    float beta = 0.f;   // eq. 5 smoothness used in training (relative to mean squared edge)
    uint32_t subject_count = 0, scan_count = 0, trial_count = 0;
    float variance_explained = 0.f;
    std::array<float, 2> rest_volume_l{};  // per gender
    std::array<bool, 2> has_gender{};      // 0 male, 1 female present in training

    // Breathing shape components G_m: basis_count x triangle_count x 9 (3x3 row-major).
    uint32_t basis_count = 0;
    std::vector<float> bases;
    std::vector<pn_model_component> components;  // basis_count
    // How write_model stores the components: 0 = float32 (.pnml version 1); 2..16 = integers of
    // at most that many bits times a step per component (version 2, model_compact.hpp), where
    // every entry of G_m is a multiple of basis_steps[m].
    uint32_t storage_bits = 0;
    std::vector<float> basis_steps;

    // w_m(s, v), stored exactly as the .pnb weight table (PN_TABLE_CUBIC_S_LINEAR_V):
    // table[k][m][2] = {intercept, slope} at s_k = s_min + k (s_max - s_min) / (s_knots - 1).
    pn_weight_table_header table_header{};
    std::vector<float> table;
    std::vector<pn_model_type_bin> bins;  // the type bins behind the knots (all of them)

    // Mean intrinsic shape D (triangle_count x 9) and mean pose a (part_count x 3 axis-angle,
    // relative to the template) of the training subjects of each gender (0 male, 1 female;
    // a gender absent from training holds the other one's).
    std::array<std::vector<float>, 2> mean_shape;
    std::array<std::vector<float>, 2> mean_pose;

    // Breathing pose (eqs. 9-10): N components P_n (part_count x 3 each), their statistics, and
    // L_g: regression[g][0 intercept / 1 slope][n] (0 for components not kept).
    uint32_t pose_component_count = 0;
    std::vector<float> pose_vectors;
    std::vector<pn_model_pose_component> pose_components;
    std::vector<float> pose_regression;
    // E(g, v) per part in the .pnb POSE layout: pose_coef[g][part][0 intercept / 1 slope][3].
    std::vector<float> pose_coef;

    std::string metadata_json = "{}";  // training statistics (a JSON object)

    size_t part_count() const { return mesh.part_names.size(); }
};

// Serializes `model` (validated first) into a .pnml image: version 1 (float32 components) when
// storage_bits is 0, version 2 (packed components, compact_model) otherwise. Deterministic: same
// model, same bytes.
Status write_model(const LearnedModel& model, std::vector<uint8_t>& out);

// Reads a .pnml image of version 1 or 2: container (magic, version, checksum, sections), every count against the
// section sizes and the format's limits before anything is allocated, every index, label, float
// and name. `name` (usually the path) prefixes errors.
Status read_model(std::span<const uint8_t> bytes, const std::string& name, LearnedModel& out);

// w_m(s, v) for all bases, in double, with the runtime's interpolation (uniform Catmull-Rom over
// s with linear ghost knots, linear in v, s and v clamped to the table's ranges). out: basis_count.
void model_weights(const LearnedModel& model, double s, double v, double* out);

// E(g, v): the breathing pose change (part_count x 3 axis-angle) for gender g in [0, 1]
// (blending male and female linearly) and volume v (clamped to the table's v range). out: 3P.
void model_pose_change(const LearnedModel& model, double g, double v, double* out);

// JSON description for `pneuma-bake info` (counts, parts, components, bins, pose, metadata).
std::string describe_model_json(const LearnedModel& model);

}  // namespace pneuma::baker
