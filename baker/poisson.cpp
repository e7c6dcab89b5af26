// The baker's one Poisson solver (poisson.hpp): displacement from per-triangle matrices,
// connected components, anchors and Dirichlet-fixed vertices, factored once.
#include "pneuma/baker/poisson.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <numeric>

namespace pneuma::baker {

struct DisplacementPoisson::Impl {
    size_t V = 0;
    std::vector<float> x;
    std::vector<uint32_t> tri;
    std::vector<int> comp;                    // component per vertex
    std::vector<int> free_index;              // -1 for pinned vertices
    std::vector<std::vector<uint32_t>> hold;  // per component: vertices whose centroid stays
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
};

DisplacementPoisson::DisplacementPoisson() = default;
DisplacementPoisson::~DisplacementPoisson() { delete impl_; }

Status DisplacementPoisson::init(const std::vector<float>& x, const std::vector<uint32_t>& tri, const std::vector<uint32_t>& anchor,
                                 const std::vector<uint32_t>& fixed) {
    delete impl_;
    impl_ = new Impl;
    Impl& m = *impl_;
    m.V = x.size() / 3;
    m.x = x;
    m.tri = tri;
    // Components (union-find over triangle edges).
    std::vector<int> parent(m.V);
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    };
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 2; ++k) {
            const int a = find((int)tri[t]), b = find((int)tri[t + 1 + k]);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
    m.comp.assign(m.V, -1);
    std::vector<int> root_comp(m.V, -1);
    int nc = 0;
    for (size_t v = 0; v < m.V; ++v) {
        const int r = find((int)v);
        if (root_comp[r] < 0) root_comp[r] = nc++;
        m.comp[v] = root_comp[r];
    }
    // Fixed vertices: Dirichlet u = 0; their components need no pin and no anchor shift.
    std::vector<bool> is_fixed(m.V, false), comp_fixed(nc, false);
    for (uint32_t f : fixed)
        if (f < m.V) is_fixed[f] = true, comp_fixed[m.comp[f]] = true;
    m.hold.assign(nc, {});
    for (uint32_t a : anchor)
        if (a < m.V) m.hold[m.comp[a]].push_back(a);
    std::vector<std::vector<uint32_t>> members(nc);
    for (size_t v = 0; v < m.V; ++v) members[m.comp[v]].push_back((uint32_t)v);
    for (int c = 0; c < nc; ++c) {
        if (comp_fixed[c]) {
            m.hold[c].clear();
            continue;
        }
        if (!m.hold[c].empty()) continue;
        std::vector<uint32_t> vs = members[c];
        std::sort(vs.begin(), vs.end(), [&](uint32_t a, uint32_t b) { return x[a * 3 + 1] < x[b * 3 + 1] || (x[a * 3 + 1] == x[b * 3 + 1] && a < b); });
        vs.resize(std::max<size_t>(1, vs.size() / 100));
        m.hold[c] = vs;
    }
    // Pin the first vertex of each component; the rest are unknowns.
    m.free_index.assign(m.V, 0);
    int nfree = 0;
    std::vector<bool> pinned_comp(nc, false);
    for (int c = 0; c < nc; ++c) pinned_comp[c] = comp_fixed[c];
    for (size_t v = 0; v < m.V; ++v) {
        if (is_fixed[v]) {
            m.free_index[v] = -1;
        } else if (!pinned_comp[m.comp[v]]) {
            pinned_comp[m.comp[v]] = true;
            m.free_index[v] = -1;
        } else {
            m.free_index[v] = nfree++;
        }
    }
    std::vector<Eigen::Triplet<double>> trip;
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const int i = m.free_index[tri[t + k]], j = m.free_index[tri[t + (k + 1) % 3]];
            if (i >= 0) trip.emplace_back(i, i, 1.0);
            if (j >= 0) trip.emplace_back(j, j, 1.0);
            if (i >= 0 && j >= 0) trip.emplace_back(i, j, -1.0), trip.emplace_back(j, i, -1.0);
        }
    Eigen::SparseMatrix<double> L(nfree, nfree);
    L.setFromTriplets(trip.begin(), trip.end());
    if (nfree > 0) {
        m.ldlt.compute(L);
        if (m.ldlt.info() != Eigen::Success) return Status::error("Poisson: the mesh Laplacian could not be factored");
    }
    return {};
}

uint32_t DisplacementPoisson::vertex_count() const { return impl_ ? (uint32_t)impl_->V : 0u; }

void DisplacementPoisson::solve(const double* G, std::vector<double>& out) const {
    const Impl& m = *impl_;
    out.assign(m.V * 3, 0.0);
    int nfree = 0;
    for (int f : m.free_index) nfree += f >= 0;
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(nfree, 3);
    for (size_t t = 0; t + 2 < m.tri.size(); t += 3) {
        const double* g = G + (t / 3) * 9;
        for (int k = 0; k < 3; ++k) {
            const uint32_t vi = m.tri[t + k], vj = m.tri[t + (k + 1) % 3];
            double e[3], ge[3];
            for (int d = 0; d < 3; ++d) e[d] = (double)m.x[vj * 3 + d] - m.x[vi * 3 + d];
            for (int r = 0; r < 3; ++r) ge[r] = g[r * 3] * e[0] + g[r * 3 + 1] * e[1] + g[r * 3 + 2] * e[2];
            const int i = m.free_index[vi], j = m.free_index[vj];
            for (int d = 0; d < 3; ++d) {
                if (j >= 0) b(j, d) += ge[d];
                if (i >= 0) b(i, d) -= ge[d];
            }
        }
    }
    Eigen::MatrixXd u = nfree > 0 ? Eigen::MatrixXd(m.ldlt.solve(b)) : Eigen::MatrixXd();
    for (size_t v = 0; v < m.V; ++v)
        if (m.free_index[v] >= 0)
            for (int d = 0; d < 3; ++d) out[v * 3 + d] = u(m.free_index[v], d);
    // Hold each component's anchor centroid still.
    std::vector<std::array<double, 3>> shift(m.hold.size(), {0, 0, 0});
    for (size_t c = 0; c < m.hold.size(); ++c) {
        if (m.hold[c].empty()) continue;  // a component with fixed vertices
        for (uint32_t a : m.hold[c])
            for (int d = 0; d < 3; ++d) shift[c][d] += out[a * 3 + d];
        for (int d = 0; d < 3; ++d) shift[c][d] /= (double)m.hold[c].size();
    }
    for (size_t v = 0; v < m.V; ++v)
        for (int d = 0; d < 3; ++d) out[v * 3 + d] -= shift[m.comp[v]][d];
}

}  // namespace pneuma::baker
