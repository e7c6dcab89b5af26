// BreathSCAPE forward (paper eq. 4) and the SCAPE Poisson step it ends with.
#include "pneuma/baker/breathscape.hpp"

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/poisson.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace pneuma::baker {

void axis_angle_to_matrix(const double r[3], double R[9]) {
    const double th = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    if (th > 1e-14) M = Eigen::AngleAxisd(th, Eigen::Vector3d(r[0] / th, r[1] / th, r[2] / th)).toRotationMatrix();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R[i * 3 + j] = M(i, j);
}

// Positions through the one displacement solver (poisson.hpp): x = rest + u where u solves
// G_t - I, so the energy sum |x_b - x_a - M_t (xh_b - xh_a)|^2 is the same one; u's anchor
// centroid stays at 0, so the anchor (the feet) centroid stays at the template's.
struct PoissonSolver::Impl {
    size_t V = 0, F = 0;
    std::vector<double> rest;  // template positions
    DisplacementPoisson solver;
};

PoissonSolver::PoissonSolver() = default;
PoissonSolver::~PoissonSolver() = default;

Status PoissonSolver::init(const TemplateMesh& mesh) {
    auto im = std::make_unique<Impl>();
    im->V = mesh.vertex_count();
    im->F = mesh.triangle_count();
    im->rest.assign(mesh.vertices.begin(), mesh.vertices.end());
    if (mesh.anchor.empty()) return Status::error("poisson: the template has no anchor vertices (resolve_anchor)");
    if (Status s = im->solver.init(mesh.vertices, mesh.triangles, mesh.anchor); !s) return Status::error("poisson: " + s.message());
    impl_ = std::move(im);
    return {};
}

void PoissonSolver::solve(const double* g, double* out) const {
    const Impl& im = *impl_;
    std::vector<double> d(g, g + im.F * 9), u;
    for (size_t t = 0; t < im.F; ++t)
        for (int k = 0; k < 3; ++k) d[t * 9 + k * 4] -= 1.0;
    im.solver.solve(d.data(), u);
    for (size_t i = 0; i < im.V * 3; ++i) out[i] = im.rest[i] + u[i];
}

BreathScape::BreathScape() = default;
BreathScape::~BreathScape() = default;

Status BreathScape::init(const LearnedModel& model) {
    model_ = &model;
    if (Status s = solver_.init(model.mesh); !s) return s;
    const TemplateMesh& m = model.mesh;
    const std::vector<uint8_t> held = held_template_vertices(m.vertices, m.triangles, m.part, m.part_names);
    std::vector<uint32_t> fixed;
    for (size_t v = 0; v < held.size(); ++v)
        if (held[v]) fixed.push_back((uint32_t)v);
    breathing_ = std::make_unique<DisplacementPoisson>();
    if (Status s = breathing_->init(m.vertices, m.triangles, m.anchor, fixed); !s) return Status::error("poisson: " + s.message());
    return {};
}

void BreathScape::gradients(const BreathParams& p, std::vector<double>& out) const { matrices(p, true, out); }

void BreathScape::matrices(const BreathParams& p, bool breathing, std::vector<double>& out) const {
    const LearnedModel& m = *model_;
    const size_t F = m.mesh.triangle_count(), P = m.part_count(), M = m.basis_count;
    const double g = std::clamp(p.gender, 0.0, 1.0);
    std::vector<double> w(M), pose(P * 3), dpose(P * 3);
    model_weights(m, p.s, p.v, w.data());
    model_pose_change(m, g, p.v, dpose.data());
    for (size_t i = 0; i < P * 3; ++i) {
        const double a = p.pose ? (double)p.pose[i] : m.mean_pose[0][i] + g * ((double)m.mean_pose[1][i] - m.mean_pose[0][i]);
        pose[i] = a + p.pose_intensity * dpose[i];
    }
    std::vector<double> R(P * 9);
    for (size_t l = 0; l < P; ++l) axis_angle_to_matrix(&pose[l * 3], &R[l * 9]);
    out.assign(F * 9, 0.0);
    for (size_t t = 0; t < F; ++t) {
        double S[9];
        for (int k = 0; k < 9; ++k) {
            double d = p.intrinsic_shape ? (double)p.intrinsic_shape[t * 9 + k]
                                         : m.mean_shape[0][t * 9 + k] + g * ((double)m.mean_shape[1][t * 9 + k] - m.mean_shape[0][t * 9 + k]);
            if (breathing)
                for (size_t b = 0; b < M; ++b) d += w[b] * m.bases[(b * F + t) * 9 + k];
            S[k] = d;
        }
        const double* Rl = &R[m.mesh.part[t] * 9];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) out[t * 9 + i * 3 + j] = Rl[i * 3] * S[j] + Rl[i * 3 + 1] * S[3 + j] + Rl[i * 3 + 2] * S[6 + j];
    }
}

void BreathScape::reconstruct(const BreathParams& p, std::vector<double>& vertices) const {
    std::vector<double> full, body, u;
    matrices(p, true, full);
    vertices.resize(model_->mesh.vertex_count() * 3);
    if (!p.hold_still_parts) {
        solver_.solve(full.data(), vertices.data());
        return;
    }
    matrices(p, false, body);
    solver_.solve(body.data(), vertices.data());
    for (size_t i = 0; i < full.size(); ++i) full[i] -= body[i];  // R (a + E) sum_m w_m G_m
    breathing_->solve(full.data(), u);
    for (size_t i = 0; i < vertices.size(); ++i) vertices[i] += u[i];
}

}  // namespace pneuma::baker
