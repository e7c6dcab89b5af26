// BreathSCAPE forward (paper eq. 4) and the SCAPE Poisson step it ends with.
#include "pneuma/baker/breathscape.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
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

struct PoissonSolver::Impl {
    size_t V = 0, F = 0;
    std::vector<uint32_t> tri;
    std::vector<double> rest;  // template positions
    std::vector<uint32_t> anchor;
    double anchor_target[3] = {0, 0, 0};
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;  // Laplacian without vertex 0
};

PoissonSolver::PoissonSolver() = default;
PoissonSolver::~PoissonSolver() = default;

Status PoissonSolver::init(const TemplateMesh& mesh) {
    auto im = std::make_unique<Impl>();
    im->V = mesh.vertex_count();
    im->F = mesh.triangle_count();
    im->tri = mesh.triangles;
    im->rest.assign(mesh.vertices.begin(), mesh.vertices.end());
    im->anchor = mesh.anchor;
    if (im->anchor.empty()) return Status::error("poisson: the template has no anchor vertices (resolve_anchor)");
    for (uint32_t a : im->anchor)
        for (int c = 0; c < 3; ++c) im->anchor_target[c] += im->rest[a * 3 + c] / (double)im->anchor.size();
    // Energy sum_t sum_{edges (a,b) of t} |x_b - x_a - M_t (xh_b - xh_a)|^2 (all three edges,
    // uniform weights). Its normal matrix is the edge-count-weighted graph Laplacian; it fixes
    // x only up to a translation, removed here by pinning vertex 0 and restored afterwards from
    // the anchor.
    const size_t n = im->V - 1;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(im->F * 12);
    for (size_t t = 0; t < im->F; ++t)
        for (int e = 0; e < 3; ++e) {
            const int a = (int)im->tri[t * 3 + e] - 1, b = (int)im->tri[t * 3 + (e + 1) % 3] - 1;
            if (a >= 0) trip.emplace_back(a, a, 1.0);
            if (b >= 0) trip.emplace_back(b, b, 1.0);
            if (a >= 0 && b >= 0) {
                trip.emplace_back(a, b, -1.0);
                trip.emplace_back(b, a, -1.0);
            }
        }
    Eigen::SparseMatrix<double> L((Eigen::Index)n, (Eigen::Index)n);
    L.setFromTriplets(trip.begin(), trip.end());
    im->ldlt.compute(L);
    if (im->ldlt.info() != Eigen::Success) return Status::error("poisson: the mesh Laplacian could not be factored (is the mesh connected?)");
    impl_ = std::move(im);
    return {};
}

void PoissonSolver::solve(const double* g, double* out) const {
    const Impl& im = *impl_;
    const size_t V = im.V;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero((Eigen::Index)V, 3);
    for (size_t t = 0; t < im.F; ++t) {
        const double* M = g + t * 9;
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = im.tri[t * 3 + e], b = im.tri[t * 3 + (e + 1) % 3];
            double d[3];
            for (int c = 0; c < 3; ++c) d[c] = im.rest[b * 3 + c] - im.rest[a * 3 + c];
            for (int r = 0; r < 3; ++r) {
                const double target = M[r * 3] * d[0] + M[r * 3 + 1] * d[1] + M[r * 3 + 2] * d[2];
                rhs(b, r) += target;
                rhs(a, r) -= target;
            }
        }
    }
    const Eigen::MatrixXd x = im.ldlt.solve(rhs.bottomRows((Eigen::Index)V - 1));
    double centroid[3] = {0, 0, 0};
    for (uint32_t a : im.anchor)
        for (int c = 0; c < 3; ++c) centroid[c] += (a == 0 ? 0.0 : x(a - 1, c)) / (double)im.anchor.size();
    for (int c = 0; c < 3; ++c) {
        const double shift = im.anchor_target[c] - centroid[c];
        out[c] = shift;
        for (size_t i = 1; i < V; ++i) out[i * 3 + c] = x((Eigen::Index)i - 1, c) + shift;
    }
}

Status BreathScape::init(const LearnedModel& model) {
    model_ = &model;
    return solver_.init(model.mesh);
}

void BreathScape::gradients(const BreathParams& p, std::vector<double>& out) const {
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
            for (size_t b = 0; b < M; ++b) d += w[b] * m.bases[(b * F + t) * 9 + k];
            S[k] = d;
        }
        const double* Rl = &R[m.mesh.part[t] * 9];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) out[t * 9 + i * 3 + j] = Rl[i * 3] * S[j] + Rl[i * 3 + 1] * S[3 + j] + Rl[i * 3 + 2] * S[6 + j];
    }
}

void BreathScape::reconstruct(const BreathParams& p, std::vector<double>& vertices) const {
    std::vector<double> g;
    gradients(p, g);
    vertices.resize(model_->mesh.vertex_count() * 3);
    solver_.solve(g.data(), vertices.data());
}

}  // namespace pneuma::baker
