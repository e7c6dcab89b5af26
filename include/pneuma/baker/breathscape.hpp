// BreathSCAPE forward (paper eq. 4): vertices from intrinsic shape, pose, breathing type s,
// volume v and gender g, by one sparse Poisson solve. The reference every faster path
// (baked bases, SIMD, GPU) is tested against.
#pragma once

#include <memory>
#include <vector>

#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/status.hpp"
#include "pneuma/baker/template_mesh.hpp"

namespace pneuma::baker {

class DisplacementPoisson;  // poisson.hpp

// The Poisson step of SCAPE for one topology: given a 3x3 matrix per triangle, finds the
// vertices whose three edges best match the matrices applied to the template's edges (least
// squares, uniform weights). The normal matrix is a graph Laplacian; it is factored once here,
// by the baker's one solver (poisson.hpp, DisplacementPoisson: positions = rest + the
// displacement that solves G_t - I).
// Anchoring: the Laplacian fixes positions only up to a translation; the solution is
// translated so that the centroid of mesh.anchor (the feet) stays at the template's anchor
// centroid. Breathing therefore never translates the feet. Thread-safe after init.
class PoissonSolver {
public:
    PoissonSolver();
    ~PoissonSolver();
    PoissonSolver(const PoissonSolver&) = delete;
    PoissonSolver& operator=(const PoissonSolver&) = delete;

    Status init(const TemplateMesh& mesh);  // mesh.anchor must be resolved (resolve_anchor)
    // gradients: triangle_count x 9 (row-major 3x3 per triangle). out: vertex_count x 3.
    void solve(const double* gradients, double* out) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Controls of eq. 4.
struct BreathParams {
    double s = 0.5;        // breathing type (chest share), clamped to the model's range
    double v = 0.0;        // volume change, litres, clamped to the model's range
    double gender = 0.0;   // 0 male .. 1 female (blends the means and the pose models)
    double pose_intensity = 1.0;  // scales E(g, v); 0 = no breathing pose
    const float* intrinsic_shape = nullptr;  // triangle_count x 9; null: the model's mean for the gender
    const float* pose = nullptr;             // part_count x 3 static pose a; null: the model's mean
    // true: the breathing term is solved with the parts breathing leaves still held (as the bake
    // solves its bases); false: with the body, anchored at the feet, as plain SCAPE (to compare
    // with scans, whose breathing also moves what the holds keep still).
    bool hold_still_parts = true;
};

// Eq. 4 for a loaded model, with the Poisson systems factored once. The body, R(a + E)(D), is
// solved as in SCAPE (anchored at the feet); the breathing term R(a + E) sum_m w_m G_m is
// solved as a displacement with the parts breathing leaves still held (held_template_vertices
// in bake.hpp: head, hands and forearms, feet, legs below the crotch), exactly as the bake
// solves its bases, so a chest that grows taller neither lifts the head nor stretches the legs.
// The breathing pose E(g, v) (joint rotations, PHYSIOLOGY.md: the thoracic kyphosis changes
// by ~16 degrees over the vital capacity) still turns the parts it rotates.
class BreathScape {
public:
    BreathScape();
    ~BreathScape();
    Status init(const LearnedModel& model);
    // Vertices (vertex_count x 3): Poisson(R(a + E(g, v)) D) + Poisson_held(R(a + E(g, v)) sum_m w_m(s, v) G_m).
    void reconstruct(const BreathParams& params, std::vector<double>& vertices) const;
    // The per-triangle matrices R(a + E(g, v)) (D + sum_m w_m(s, v) G_m) of eq. 4.
    void gradients(const BreathParams& params, std::vector<double>& gradients) const;
    const PoissonSolver& solver() const { return solver_; }

private:
    void matrices(const BreathParams& params, bool breathing, std::vector<double>& out) const;
    const LearnedModel* model_ = nullptr;
    PoissonSolver solver_;
    std::unique_ptr<DisplacementPoisson> breathing_;
};

// Rotation matrix (row-major 3x3) of an axis-angle vector (Rodrigues).
void axis_angle_to_matrix(const double r[3], double R[9]);

}  // namespace pneuma::baker
