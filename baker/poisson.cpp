// The baker's one Poisson solver (poisson.hpp): displacement from per-triangle matrices,
// connected components, anchors and Dirichlet-fixed vertices, factored once.
#include "pneuma/baker/poisson.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <numeric>

namespace pneuma::baker {

// The factor is Eigen's (SimplicialLDLT: P A P^T = L D L^T with a fill-reducing permutation P),
// copied out after init so that solve() can back-substitute the three coordinate columns in one
// pass over L: Eigen's sparse triangular solve walks the factor once per right-hand-side column
// (three passes each way) and its in-place permutation allocates a mask per call; one pass over
// interleaved xyz halves the solve (0.55 against 1.15 ms on the 10,893-vertex template anchored
// at the feet, 233k entries in L). Every entry receives the same operations in the same order as
// in Eigen's solve, so the results are the same bits.
struct DisplacementPoisson::Impl {
    size_t V = 0;
    int nfree = 0;
    std::vector<double> edge;                 // per triangle corner k: x[tri[k+1]] - x[tri[k]], 9 per triangle
    std::vector<int> comp;                    // component per vertex
    // Per vertex: its unknown's row in P's order; pinned vertices get row nfree, a scratch row
    // that the right-hand side may write and the substitutions never read (no branch per edge).
    std::vector<int> slot;
    std::vector<int> corner_slot;             // slot of every triangle corner
    std::vector<std::vector<uint32_t>> hold;  // per component: vertices whose centroid stays
    // Strictly lower part of the unit-diagonal L, column by column (CSC), and 1 / D.
    std::vector<int> l_start, l_row;
    std::vector<double> l_value, inv_d;
};

DisplacementPoisson::DisplacementPoisson() = default;
DisplacementPoisson::~DisplacementPoisson() { delete impl_; }

Status DisplacementPoisson::init(const std::vector<float>& x, const std::vector<uint32_t>& tri, const std::vector<uint32_t>& anchor,
                                 const std::vector<uint32_t>& fixed) {
    delete impl_;
    impl_ = new Impl;
    Impl& m = *impl_;
    m.V = x.size() / 3;
    m.edge.resize(tri.size() * 3);
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d)
                m.edge[(t + k) * 3 + d] = (double)x[tri[t + (k + 1) % 3] * 3 + d] - x[tri[t + k] * 3 + d];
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
    std::vector<int> free_index(m.V, 0);
    int nfree = 0;
    std::vector<bool> pinned_comp(nc, false);
    for (int c = 0; c < nc; ++c) pinned_comp[c] = comp_fixed[c];
    for (size_t v = 0; v < m.V; ++v) {
        if (is_fixed[v]) {
            free_index[v] = -1;
        } else if (!pinned_comp[m.comp[v]]) {
            pinned_comp[m.comp[v]] = true;
            free_index[v] = -1;
        } else {
            free_index[v] = nfree++;
        }
    }
    std::vector<Eigen::Triplet<double>> trip;
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const int i = free_index[tri[t + k]], j = free_index[tri[t + (k + 1) % 3]];
            if (i >= 0) trip.emplace_back(i, i, 1.0);
            if (j >= 0) trip.emplace_back(j, j, 1.0);
            if (i >= 0 && j >= 0) trip.emplace_back(i, j, -1.0), trip.emplace_back(j, i, -1.0);
        }
    Eigen::SparseMatrix<double> L(nfree, nfree);
    L.setFromTriplets(trip.begin(), trip.end());
    m.nfree = nfree;
    m.slot.assign(m.V, nfree);
    m.l_start.assign(1, 0);
    if (nfree > 0) {
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(L);
        if (ldlt.info() != Eigen::Success) return Status::error("Poisson: the mesh Laplacian could not be factored");
        // Eigen solves x = P^-1 L^-T D^-1 L^-1 P b, where (P b)[P.indices()[i]] = b[i].
        const auto& perm = ldlt.permutationP().indices();
        for (size_t v = 0; v < m.V; ++v)
            if (free_index[v] >= 0) m.slot[v] = perm[free_index[v]];
        const Eigen::SparseMatrix<double>& f = ldlt.matrixL().nestedExpression();
        for (int c = 0; c < nfree; ++c) {
            for (Eigen::SparseMatrix<double>::InnerIterator it(f, c); it; ++it)
                if (it.row() > c) m.l_row.push_back((int)it.row()), m.l_value.push_back(it.value());
            m.l_start.push_back((int)m.l_row.size());
        }
        m.inv_d.resize(nfree);
        for (int i = 0; i < nfree; ++i) m.inv_d[i] = 1.0 / ldlt.vectorD()[i];  // Eigen multiplies by D's inverse too
    }
    m.corner_slot.resize(tri.size());
    for (size_t c = 0; c < tri.size(); ++c) m.corner_slot[c] = m.slot[tri[c]];
    return {};
}

uint32_t DisplacementPoisson::vertex_count() const { return impl_ ? (uint32_t)impl_->V : 0u; }

void DisplacementPoisson::solve(const double* G, std::vector<double>& out) const {
    std::vector<double> scratch;
    out.resize(impl_->V * 3);
    solve(G, out.data(), scratch);
}

void DisplacementPoisson::solve(const double* G, double* out, std::vector<double>& scratch) const {
    const Impl& m = *impl_;
    const size_t n = (size_t)m.nfree;
    const size_t rows = n + 1;  // the unknowns and the pinned vertices' scratch row
    if (scratch.size() < rows * 3 + m.hold.size() * 3) scratch.resize(rows * 3 + m.hold.size() * 3);
    double* y = scratch.data();  // right-hand side, then the solution, xyz interleaved, in P's order
    std::fill(y, y + rows * 3, 0.0);
    for (size_t t = 0; t + 2 < m.corner_slot.size(); t += 3) {
        const double* g = G + (t / 3) * 9;
        for (int k = 0; k < 3; ++k) {
            const double* e = &m.edge[(t + k) * 3];
            double ge[3];
            for (int r = 0; r < 3; ++r) ge[r] = g[r * 3] * e[0] + g[r * 3 + 1] * e[1] + g[r * 3 + 2] * e[2];
            double* yi = y + size_t(m.corner_slot[t + k]) * 3;
            double* yj = y + size_t(m.corner_slot[t + (k + 1) % 3]) * 3;
            for (int d = 0; d < 3; ++d) yj[d] += ge[d], yi[d] -= ge[d];
        }
    }
    const int* start = m.l_start.data();
    const int* row = m.l_row.data();
    const double* val = m.l_value.data();
    for (size_t c = 0; c < n; ++c) {  // L z = P b, column by column
        const double a = y[c * 3], b = y[c * 3 + 1], d = y[c * 3 + 2];
        for (int p = start[c]; p < start[c + 1]; ++p) {
            double* yr = y + size_t(row[p]) * 3;
            const double l = val[p];
            yr[0] -= l * a, yr[1] -= l * b, yr[2] -= l * d;
        }
    }
    for (size_t c = 0; c < n; ++c)
        for (int k = 0; k < 3; ++k) y[c * 3 + k] = m.inv_d[c] * y[c * 3 + k];
    for (size_t c = n; c-- > 0;) {  // L^T x = D^-1 z, row c of L^T = column c of L
        double a = y[c * 3], b = y[c * 3 + 1], d = y[c * 3 + 2];
        for (int p = start[c]; p < start[c + 1]; ++p) {
            const double* yr = y + size_t(row[p]) * 3;
            const double l = val[p];
            a -= l * yr[0], b -= l * yr[1], d -= l * yr[2];
        }
        y[c * 3] = a, y[c * 3 + 1] = b, y[c * 3 + 2] = d;
    }
    y[n * 3] = y[n * 3 + 1] = y[n * 3 + 2] = 0.0;  // the pinned vertices' displacement
    for (size_t v = 0; v < m.V; ++v)
        for (int k = 0; k < 3; ++k) out[v * 3 + k] = y[size_t(m.slot[v]) * 3 + k];
    // Hold each component's anchor centroid still.
    double* shift = y + rows * 3;
    for (size_t c = 0; c < m.hold.size(); ++c) {
        shift[c * 3] = shift[c * 3 + 1] = shift[c * 3 + 2] = 0.0;
        if (m.hold[c].empty()) continue;  // a component with fixed vertices
        for (uint32_t a : m.hold[c])
            for (int d = 0; d < 3; ++d) shift[c * 3 + d] += out[a * 3 + d];
        for (int d = 0; d < 3; ++d) shift[c * 3 + d] /= (double)m.hold[c].size();
    }
    for (size_t v = 0; v < m.V; ++v)
        for (int d = 0; d < 3; ++d) out[v * 3 + d] -= shift[m.comp[v] * 3 + d];
}

}  // namespace pneuma::baker
