// Paper section 4.2: part rotations by least-squares rigid alignment, and the shape
// deformation gradients S of eq. 5, factored once per template and beta.
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "pneuma/baker/learn.hpp"

namespace pneuma::baker {
namespace {

// Axis-angle of a rotation matrix, robust near 0 and near pi.
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.axis() * aa.angle();
}

}  // namespace

void part_rotations(const TemplateMesh& mesh, const float* x, float* pose) {
    const size_t P = mesh.part_names.size(), F = mesh.triangle_count(), V = mesh.vertex_count();
    // vertex -> parts: a vertex on a part boundary belongs to every part it touches
    std::vector<std::vector<uint32_t>> verts(P);
    {
        std::vector<uint8_t> mark(V);
        for (size_t p = 0; p < P; ++p) {
            std::fill(mark.begin(), mark.end(), 0);
            for (size_t t = 0; t < F; ++t)
                if (mesh.part[t] == p)
                    for (int k = 0; k < 3; ++k) mark[mesh.triangles[t * 3 + k]] = 1;
            for (size_t i = 0; i < V; ++i)
                if (mark[i]) verts[p].push_back((uint32_t)i);
        }
    }
    for (size_t p = 0; p < P; ++p) {
        Eigen::Vector3d ct = Eigen::Vector3d::Zero(), cs = Eigen::Vector3d::Zero();
        for (uint32_t i : verts[p]) {
            ct += Eigen::Vector3d(mesh.vertices[i * 3], mesh.vertices[i * 3 + 1], mesh.vertices[i * 3 + 2]);
            cs += Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]);
        }
        ct /= (double)verts[p].size();
        cs /= (double)verts[p].size();
        Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
        for (uint32_t i : verts[p])
            H += (Eigen::Vector3d(mesh.vertices[i * 3], mesh.vertices[i * 3 + 1], mesh.vertices[i * 3 + 2]) - ct) *
                 (Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]) - cs).transpose();
        Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
        D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
        const Eigen::Vector3d r = rotation_vector(svd.matrixV() * D * svd.matrixU().transpose());
        for (int c = 0; c < 3; ++c) pose[p * 3 + c] = (float)r[c];
    }
}

struct ShapeFitter::Impl {
    const TemplateMesh* mesh_copy = nullptr;
    TemplateMesh mesh;
    size_t V = 0, F = 0, P = 0;
    std::vector<double> edges;  // F x 2 x 3 template edges (v1 - v0, v2 - v0)
    std::vector<std::vector<uint32_t>> part_vertices;
    std::vector<Eigen::Vector3d> part_center;
    // LDL^T factor of the permuted eq. 5 matrix, as plain arrays for the multi-column solve
    std::vector<int> Lp, Li;
    std::vector<double> Lx, Dinv;
    std::vector<int> perm;  // (P b)[perm[i]] = b[i]
    size_t n = 0;

    // Solves A X = B in place for nrhs columns, X row-major (n x nrhs). One pass over the factor
    // for all columns: the triangular solves stream L once instead of once per column.
    void solve(std::vector<double>& X, size_t nrhs, std::vector<double>& tmp) const {
        tmp.resize(X.size());
        for (size_t i = 0; i < n; ++i) std::copy_n(&X[i * nrhs], nrhs, &tmp[size_t(perm[i]) * nrhs]);
        for (size_t j = 0; j < n; ++j) {
            const double* xj = &tmp[j * nrhs];
            for (int p = Lp[j]; p < Lp[j + 1]; ++p) {
                const int i = Li[p];
                if ((size_t)i <= j) continue;
                double* xi = &tmp[size_t(i) * nrhs];
                const double l = Lx[p];
                for (size_t c = 0; c < nrhs; ++c) xi[c] -= l * xj[c];
            }
        }
        for (size_t j = 0; j < n; ++j) {
            double* xj = &tmp[j * nrhs];
            for (size_t c = 0; c < nrhs; ++c) xj[c] *= Dinv[j];
        }
        for (size_t j = n; j-- > 0;) {
            double* xj = &tmp[j * nrhs];
            for (int p = Lp[j]; p < Lp[j + 1]; ++p) {
                const int i = Li[p];
                if ((size_t)i <= j) continue;
                const double* xi = &tmp[size_t(i) * nrhs];
                const double l = Lx[p];
                for (size_t c = 0; c < nrhs; ++c) xj[c] -= l * xi[c];
            }
        }
        for (size_t i = 0; i < n; ++i) std::copy_n(&tmp[size_t(perm[i]) * nrhs], nrhs, &X[i * nrhs]);
    }
};

ShapeFitter::ShapeFitter() = default;
ShapeFitter::~ShapeFitter() = default;

uint64_t ShapeFitter::factor_nonzeros() const { return impl_ ? impl_->Lx.size() : 0; }

Status ShapeFitter::init(const TemplateMesh& mesh, float beta) {
    if (!(beta > 0) || !std::isfinite(beta)) return Status::error("learn: beta must be a positive number");
    auto im = std::make_unique<Impl>();
    im->mesh = mesh;
    const TemplateMesh& m = im->mesh;
    const size_t V = im->V = m.vertex_count(), F = im->F = m.triangle_count(), P = im->P = m.part_names.size();
    im->edges.resize(F * 6);
    double mean_sq = 0;
    for (size_t t = 0; t < F; ++t) {
        const uint32_t* tri = &m.triangles[t * 3];
        for (int e = 0; e < 2; ++e)
            for (int c = 0; c < 3; ++c) {
                const double d = (double)m.vertices[tri[e + 1] * 3 + c] - m.vertices[tri[0] * 3 + c];
                im->edges[t * 6 + e * 3 + c] = d;
                mean_sq += d * d;
            }
    }
    mean_sq /= double(F * 2);
    // Adjacent triangles: those sharing an edge.
    std::unordered_map<uint64_t, uint32_t> edge_tri;
    edge_tri.reserve(F * 3);
    std::vector<std::pair<uint32_t, uint32_t>> adj;
    for (size_t t = 0; t < F; ++t)
        for (int e = 0; e < 3; ++e) {
            uint32_t a = m.triangles[t * 3 + e], b = m.triangles[t * 3 + (e + 1) % 3];
            if (a > b) std::swap(a, b);
            const uint64_t key = (uint64_t(a) << 32) | b;
            auto [it, fresh] = edge_tri.emplace(key, (uint32_t)t);
            if (!fresh) adj.emplace_back(it->second, (uint32_t)t);
        }
    // Eq. 5 for one row k of every S_t: unknowns s[3t + c] = S_t(k, c).
    // Data: sum_t sum_e (s_t . e_te - u_tek)^2 -> block sum_e e e^T; smoothness beta' sum_adj |s_t1 - s_t2|^2.
    const double b = double(beta) * mean_sq;
    const size_t n = im->n = F * 3;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(F * 9 + adj.size() * 12);
    for (size_t t = 0; t < F; ++t)
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) {
                double v = 0;
                for (int e = 0; e < 2; ++e) v += im->edges[t * 6 + e * 3 + r] * im->edges[t * 6 + e * 3 + c];
                trip.emplace_back((int)(t * 3 + r), (int)(t * 3 + c), v);
            }
    for (auto [t1, t2] : adj)
        for (int c = 0; c < 3; ++c) {
            const int i = (int)(t1 * 3 + c), j = (int)(t2 * 3 + c);
            trip.emplace_back(i, i, b);
            trip.emplace_back(j, j, b);
            trip.emplace_back(i, j, -b);
            trip.emplace_back(j, i, -b);
        }
    Eigen::SparseMatrix<double> A((Eigen::Index)n, (Eigen::Index)n);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    if (ldlt.info() != Eigen::Success) return Status::error("learn: the eq. 5 system could not be factored (template disconnected?)");
    const auto& L = ldlt.matrixL().nestedExpression();
    im->Lp.assign(L.outerIndexPtr(), L.outerIndexPtr() + n + 1);
    im->Li.assign(L.innerIndexPtr(), L.innerIndexPtr() + L.nonZeros());
    im->Lx.assign(L.valuePtr(), L.valuePtr() + L.nonZeros());
    // compressed storage: outer pointers may have gaps only if uncompressed; Eigen's factor is compressed
    const Eigen::VectorXd D = ldlt.vectorD();
    im->Dinv.resize(n);
    for (size_t i = 0; i < n; ++i) {
        if (!(D[i] > 0)) return Status::error("learn: the eq. 5 system is not positive definite");
        im->Dinv[i] = 1.0 / D[i];
    }
    im->perm.resize(n);
    if (ldlt.permutationP().size() == (Eigen::Index)n)
        for (size_t i = 0; i < n; ++i) im->perm[i] = ldlt.permutationP().indices()[i];
    else
        for (size_t i = 0; i < n; ++i) im->perm[i] = (int)i;
    // Parts for Kabsch.
    im->part_vertices.assign(P, {});
    std::vector<uint8_t> mark(V);
    for (size_t p = 0; p < P; ++p) {
        std::fill(mark.begin(), mark.end(), 0);
        for (size_t t = 0; t < F; ++t)
            if (m.part[t] == p)
                for (int k = 0; k < 3; ++k) mark[m.triangles[t * 3 + k]] = 1;
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (size_t i = 0; i < V; ++i)
            if (mark[i]) {
                im->part_vertices[p].push_back((uint32_t)i);
                c += Eigen::Vector3d(m.vertices[i * 3], m.vertices[i * 3 + 1], m.vertices[i * 3 + 2]);
            }
        im->part_center.push_back(c / (double)std::max<size_t>(1, im->part_vertices[p].size()));
    }
    impl_ = std::move(im);
    return {};
}

void ShapeFitter::fit(const float* const* scans, size_t count, ScanFit* out) const {
    const Impl& im = *impl_;
    const TemplateMesh& m = im.mesh;
    const size_t F = im.F, P = im.P, nrhs = count * 3;
    std::vector<double> X(im.n * nrhs, 0.0), tmp;
    std::vector<Eigen::Matrix3d> Rt(P);
    for (size_t s = 0; s < count; ++s) {
        const float* x = scans[s];
        ScanFit& fit = out[s];
        fit.pose.resize(P * 3);
        // Kabsch per part (rotation of the part from the template to the scan).
        for (size_t p = 0; p < P; ++p) {
            Eigen::Vector3d cs = Eigen::Vector3d::Zero();
            for (uint32_t i : im.part_vertices[p]) cs += Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]);
            cs /= (double)im.part_vertices[p].size();
            Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
            for (uint32_t i : im.part_vertices[p])
                H += (Eigen::Vector3d(m.vertices[i * 3], m.vertices[i * 3 + 1], m.vertices[i * 3 + 2]) - im.part_center[p]) *
                     (Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]) - cs).transpose();
            Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
            Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
            D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
            const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
            Rt[p] = R.transpose();
            const Eigen::Vector3d r = rotation_vector(R);
            for (int c = 0; c < 3; ++c) fit.pose[p * 3 + c] = (float)r[c];
        }
        // Right-hand sides: sum_e e_te * (R^T v_te)_k for row k, column 3s + k.
        for (size_t t = 0; t < F; ++t) {
            const uint32_t* tri = &m.triangles[t * 3];
            const Eigen::Vector3d x0(x[tri[0] * 3], x[tri[0] * 3 + 1], x[tri[0] * 3 + 2]);
            Eigen::Vector3d u[2];
            for (int e = 0; e < 2; ++e) {
                const uint32_t i = tri[e + 1];
                u[e] = Rt[m.part[t]] * (Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]) - x0);
            }
            for (int c = 0; c < 3; ++c) {
                double* row = &X[(t * 3 + c) * nrhs + s * 3];
                for (int k = 0; k < 3; ++k) row[k] = im.edges[t * 6 + c] * u[0][k] + im.edges[t * 6 + 3 + c] * u[1][k];
            }
        }
        fit.volume_l = mesh_volume_l(m, x);
    }
    im.solve(X, nrhs, tmp);
    for (size_t s = 0; s < count; ++s) {
        std::vector<float>& S = out[s].shape;
        S.resize(F * 9);
        for (size_t t = 0; t < F; ++t)
            for (int c = 0; c < 3; ++c)
                for (int k = 0; k < 3; ++k) S[t * 9 + k * 3 + c] = (float)X[(t * 3 + c) * nrhs + s * 3 + k];
    }
}

}  // namespace pneuma::baker
