// Non-rigid fit of the whole template onto the character (transfer path): iterative closest
// points with a smooth-displacement prior, stiff first and looser later (the scheme of
// non-rigid ICP, Amberg, Romdhani and Vetter, CVPR 2007, with a membrane energy on the
// per-iteration displacement instead of per-vertex affine transforms). Each iteration solves
//     min  sum_i w_i |x_i - p_i|^2 + sum_j r_j |B_j x - y_j|^2 + alpha (x - x0)^T L (x - x0)
// over the template's vertices x (x0 the previous iterate, L its graph Laplacian): p_i is the
// closest point of template vertex i on the character's surface of its own body class, and
// y_j a character vertex pulling its closest point B_j x on the template (barycentric), so the
// template also reaches what it does not yet cover (a belly, a chest). Correspondences whose
// normals disagree or that lie far away get no weight. One sparse factorisation per iteration
// (Eigen SimplicialLDLT, pattern analysed once).
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>

#include "closest_point.hpp"
#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

using glm::dvec3;
constexpr int kClasses = 6;
// Stiffness of the as-rigid-as-possible term, first and last iteration (relative to a data weight
// of 1 per vertex), local/global steps per iteration, and the smallest cosine between the
// normals of a pair. Chosen on the MakeHuman body and CesiumMan (docs/characters.md): stiffer
// ends leave the fit centimetres off the belly and chest, looser ones let the crotch fold.
constexpr double kAlpha0 = 10.0, kAlpha1 = 0.2, kNormal = 0.3;
constexpr int kInner = 3;

dvec3 at(const std::vector<float>& x, size_t v) { return dvec3(x[v * 3], x[v * 3 + 1], x[v * 3 + 2]); }

std::vector<dvec3> vertex_normals(const std::vector<float>& x, const std::vector<uint32_t>& tri) {
    std::vector<dvec3> n(x.size() / 3, dvec3(0));
    for (size_t t = 0; t + 2 < tri.size(); t += 3) {
        const dvec3 f = glm::cross(at(x, tri[t + 1]) - at(x, tri[t]), at(x, tri[t + 2]) - at(x, tri[t]));
        for (int k = 0; k < 3; ++k) n[tri[t + k]] += f;
    }
    for (dvec3& v : n) v = glm::length(v) > 0 ? glm::normalize(v) : dvec3(0, 1, 0);
    return n;
}

dvec3 triangle_normal(const std::vector<float>& x, const std::vector<uint32_t>& tri, int t) {
    const dvec3 f = glm::cross(at(x, tri[t * 3 + 1]) - at(x, tri[t * 3]), at(x, tri[t * 3 + 2]) - at(x, tri[t * 3]));
    return glm::length(f) > 0 ? glm::normalize(f) : dvec3(0);
}

// Triangles of each body class: a triangle belongs to a class when two of its corners do.
std::vector<std::vector<uint32_t>> triangles_by_class(const std::vector<uint32_t>& tri, const std::vector<uint8_t>& vclass) {
    std::vector<std::vector<uint32_t>> out(kClasses);
    for (uint32_t t = 0; t * 3 + 2 < tri.size(); ++t) {
        int count[kClasses] = {0};
        for (int k = 0; k < 3; ++k) ++count[vclass[tri[t * 3 + k]]];
        for (int c = 0; c < kClasses; ++c)
            if (count[c] >= 2) out[c].push_back(t);
    }
    return out;
}

// Graph Laplacian (degree - adjacency) of the template's edges.
Eigen::SparseMatrix<double> graph_laplacian(size_t V, const std::vector<uint32_t>& tri) {
    std::vector<Eigen::Triplet<double>> t;
    std::vector<std::vector<uint32_t>> nb(V);
    for (size_t i = 0; i + 2 < tri.size(); i += 3)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = tri[i + k], b = tri[i + (k + 1) % 3];
            nb[a].push_back(b), nb[b].push_back(a);
        }
    for (uint32_t v = 0; v < V; ++v) {
        std::sort(nb[v].begin(), nb[v].end());
        nb[v].erase(std::unique(nb[v].begin(), nb[v].end()), nb[v].end());
        t.emplace_back(v, v, (double)nb[v].size());
        for (uint32_t w : nb[v]) t.emplace_back(v, w, -1.0);
    }
    Eigen::SparseMatrix<double> L((Eigen::Index)V, (Eigen::Index)V);
    L.setFromTriplets(t.begin(), t.end());
    return L;
}

struct Correspondences {
    std::vector<double> w;          // per template vertex
    std::vector<dvec3> p;           // per template vertex target
    std::vector<Eigen::Triplet<double>> rev;  // reverse rows' normal-equation entries
    Eigen::MatrixXd rev_rhs;        // V x 3
    double sq_fwd = 0, sq_rev = 0;  // sums of squared distances (weighted pairs)
    size_t n_fwd = 0, n_rev = 0;
};

// Neighbour lists of the template (its edges).
std::vector<std::vector<uint32_t>> neighbours(size_t V, const std::vector<uint32_t>& tri) {
    std::vector<std::vector<uint32_t>> nb(V);
    for (size_t i = 0; i + 2 < tri.size(); i += 3)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = tri[i + k], b = tri[i + (k + 1) % 3];
            nb[a].push_back(b), nb[b].push_back(a);
        }
    for (auto& n : nb) {
        std::sort(n.begin(), n.end());
        n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    return nb;
}

// The local step of as-rigid-as-possible deformation (Sorkine and Alexa 2007) with a scale per
// vertex: the similarity s_i R_i that best takes the reference one-ring edges to the current
// ones (R_i from the SVD of their covariance, s_i from the singular values), s clamped to
// [0.6, 1.6] so that girth may change but nothing collapses.
std::vector<glm::dmat3> local_similarities(const std::vector<float>& x, const std::vector<float>& x0, const std::vector<std::vector<uint32_t>>& nb) {
    std::vector<glm::dmat3> T(nb.size(), glm::dmat3(1.0));
    for (size_t i = 0; i < nb.size(); ++i) {
        Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
        double e0 = 0;
        for (uint32_t j : nb[i]) {
            const Eigen::Vector3d a(x0[i * 3] - x0[j * 3], x0[i * 3 + 1] - x0[j * 3 + 1], x0[i * 3 + 2] - x0[j * 3 + 2]);
            const Eigen::Vector3d b(x[i * 3] - x[j * 3], x[i * 3 + 1] - x[j * 3 + 1], x[i * 3 + 2] - x[j * 3 + 2]);
            S += b * a.transpose();
            e0 += a.squaredNorm();
        }
        if (e0 <= 0) continue;
        const Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::Matrix3d U = svd.matrixU();
        const Eigen::Matrix3d V = svd.matrixV();
        Eigen::Vector3d sig = svd.singularValues();
        if ((U * V.transpose()).determinant() < 0) U.col(2) *= -1, sig(2) = -sig(2);
        const Eigen::Matrix3d R = U * V.transpose();
        const double sc = std::clamp(sig.sum() / e0, 0.6, 1.6);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) T[i][c][r] = sc * R(r, c);  // glm is column-major
    }
    return T;
}

// The global step's right-hand side: b_i = sum_j (T_i + T_j) / 2 (x0_i - x0_j).
Eigen::MatrixXd arap_rhs(const std::vector<float>& x0, const std::vector<std::vector<uint32_t>>& nb, const std::vector<glm::dmat3>& T) {
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero((Eigen::Index)nb.size(), 3);
    for (size_t i = 0; i < nb.size(); ++i)
        for (uint32_t j : nb[i]) {
            const glm::dvec3 e(x0[i * 3] - x0[j * 3], x0[i * 3 + 1] - x0[j * 3 + 1], x0[i * 3 + 2] - x0[j * 3 + 2]);
            const glm::dvec3 r = 0.5 * (T[i] * e + T[j] * e);
            for (int k = 0; k < 3; ++k) b((Eigen::Index)i, k) += r[k];
        }
    return b;
}

// Forward pairs: each template vertex to its own class on the character.
void forward_pairs(Context& cx, const std::vector<detail::TriangleGrid>& ch_grid, double dmax, Correspondences& c) {
    const std::vector<dvec3> n = vertex_normals(cx.fitted, cx.model.triangles);
    c.w.assign(cx.TV, 0.0), c.p.assign(cx.TV, dvec3(0));
    for (size_t v = 0; v < cx.TV; ++v) {
        const detail::TriangleGrid& g = ch_grid[cx.tpl_vclass[v]];
        if (g.empty()) continue;
        const detail::ClosestHit h = g.closest(&cx.fitted[v * 3]);
        if (h.triangle < 0 || h.distance > dmax) continue;
        if (glm::dot(triangle_normal(cx.ch.positions, cx.ch.indices, h.triangle), n[v]) < kNormal) continue;
        dvec3 q(0);
        for (int k = 0; k < 3; ++k) q += (double)h.bary[k] * at(cx.ch.positions, cx.ch.indices[h.triangle * 3 + k]);
        c.w[v] = 1.0, c.p[v] = q;
        c.sq_fwd += (double)h.distance * h.distance, ++c.n_fwd;
    }
}

// Reverse pairs: each character vertex (one per welded point) to its class on the template.
void reverse_pairs(Context& cx, const std::vector<uint32_t>& ch_points, const std::vector<dvec3>& ch_normals,
                   const std::vector<std::vector<uint32_t>>& tpl_by_class, double dmax, double weight, Correspondences& c) {
    std::vector<detail::TriangleGrid> grid(kClasses);
    for (int k = 0; k < kClasses; ++k)
        if (!tpl_by_class[k].empty()) grid[k].build(&cx.fitted, &cx.model.triangles, tpl_by_class[k]);
    c.rev.clear();
    c.rev_rhs = Eigen::MatrixXd::Zero((Eigen::Index)cx.TV, 3);
    for (uint32_t j : ch_points) {
        const detail::TriangleGrid& g = grid[cx.out.vertex_class[j]];
        if (g.empty()) continue;
        const detail::ClosestHit h = g.closest(&cx.ch.positions[size_t(j) * 3]);
        if (h.triangle < 0 || h.distance > dmax) continue;
        if (glm::dot(triangle_normal(cx.fitted, cx.model.triangles, h.triangle), ch_normals[j]) < kNormal) continue;
        const uint32_t* tv = &cx.model.triangles[size_t(h.triangle) * 3];
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) c.rev.emplace_back(tv[a], tv[b], weight * h.bary[a] * h.bary[b]);
            for (int k = 0; k < 3; ++k) c.rev_rhs(tv[a], k) += weight * h.bary[a] * cx.ch.positions[size_t(j) * 3 + k];
        }
        c.sq_rev += (double)h.distance * h.distance, ++c.n_rev;
    }
}

}  // namespace

Status fit_template(Context& cx) {
    BakeReport& rep = cx.out.report;
    const std::vector<uint32_t>& T = cx.model.triangles;
    if (cx.o.fit_iterations == 0) {
        rep.notes.push_back("no non-rigid fit (disabled)");
        return {};
    }
    // Everything but clothes (they would pull the template off the body); separate body parts
    // (a head or limbs as their own meshes) count.
    std::vector<std::vector<uint32_t>> ch_by_class = triangles_by_class(cx.ch.indices, cx.out.vertex_class);
    if (!cx.body.clothing.empty())
        for (auto& list : ch_by_class)
            list.erase(std::remove_if(list.begin(), list.end(), [&](uint32_t t) { return cx.body.clothing[cx.ch.indices[t * 3]] != 0; }), list.end());
    if (ch_by_class[(int)BodyClass::Torso].empty()) {
        rep.notes.push_back("no non-rigid fit: no torso triangles found on the character");
        return {};
    }
    std::vector<detail::TriangleGrid> ch_grid(kClasses);
    for (int k = 0; k < kClasses; ++k)
        if (!ch_by_class[k].empty()) ch_grid[k].build(&cx.ch.positions, &cx.ch.indices, ch_by_class[k]);
    // Reverse points: one per welded character vertex, clothes left out (surface.cpp, find_body).
    std::vector<uint32_t> weld;
    welded_neighbours(cx.ch.positions, cx.ch.indices, weld);
    std::vector<uint32_t> ch_points;
    for (uint32_t v = 0; v < cx.N; ++v)
        if (weld[v] == v && (cx.body.clothing.empty() || !cx.body.clothing[v])) ch_points.push_back(v);
    const std::vector<dvec3> ch_normals = vertex_normals(cx.ch.positions, cx.ch.indices);
    const Eigen::SparseMatrix<double> L = graph_laplacian(cx.TV, T);
    const std::vector<std::vector<uint32_t>> nb = neighbours(cx.TV, T);
    const std::vector<float> x0 = cx.fitted;  // the aligned template: the shape the fit keeps locally
    const double H = cx.ch.height_m > 0 ? cx.ch.height_m : 1.7;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
    bool analysed = false;
    const uint32_t iters = cx.o.fit_iterations;
    Correspondences c;
    const std::vector<std::vector<uint32_t>> tpl_by_class = triangles_by_class(T, cx.tpl_vclass);
    for (uint32_t it = 0; it < iters; ++it) {
        // Stiffness from kAlpha0 down to kAlpha1 (geometric), search radius from 10% to 3% of the height.
        const double f = iters > 1 ? (double)it / (iters - 1) : 1.0;
        const double alpha = kAlpha0 * std::pow(kAlpha1 / kAlpha0, f), dmax = H * (0.10 + (0.03 - 0.10) * f);
        c = Correspondences{};
        forward_pairs(cx, ch_grid, dmax, c);
        reverse_pairs(cx, ch_points, ch_normals, tpl_by_class, dmax, 0.5 * (double)cx.TV / std::max<size_t>(1, ch_points.size()), c);
        std::vector<Eigen::Triplet<double>> trip = c.rev;
        Eigen::MatrixXd data = c.rev_rhs;
        for (size_t v = 0; v < cx.TV; ++v) {
            trip.emplace_back((int)v, (int)v, c.w[v]);
            for (int k = 0; k < 3; ++k) data((Eigen::Index)v, k) += c.w[v] * c.p[v][k];
        }
        Eigen::SparseMatrix<double> A((Eigen::Index)cx.TV, (Eigen::Index)cx.TV);
        A.setFromTriplets(trip.begin(), trip.end());
        A += alpha * L;
        // The graph Laplacian leaves a translation free where no vertex has a pair: a tiny pull to
        // the current positions fixes it.
        for (size_t v = 0; v < cx.TV; ++v) A.coeffRef((Eigen::Index)v, (Eigen::Index)v) += 1e-6;
        if (!analysed) ldlt.analyzePattern(A), analysed = true;
        ldlt.factorize(A);
        if (ldlt.info() != Eigen::Success) return Status::error(cx.at + "non-rigid fit: the fit's linear system could not be factored");
        for (int k = 0; k < kInner; ++k) {
            const std::vector<glm::dmat3> Tl = local_similarities(cx.fitted, x0, nb);
            Eigen::MatrixXd rhs = data + alpha * arap_rhs(x0, nb, Tl);
            for (size_t v = 0; v < cx.TV; ++v)
                for (int q = 0; q < 3; ++q) rhs((Eigen::Index)v, q) += 1e-6 * cx.fitted[v * 3 + q];
            const Eigen::MatrixXd x = ldlt.solve(rhs);
            for (size_t v = 0; v < cx.TV; ++v)
                for (int q = 0; q < 3; ++q) cx.fitted[v * 3 + q] = (float)x((Eigen::Index)v, q);
        }
        if (!cx.by_skin && it + 1 == iters / 2) classes_from_template(cx, cx.fitted);  // classes against the half-fitted template
        if (cx.cancelled(0.15f + 0.2f * (it + 1) / iters, "fit")) return cx.cancel();
    }
    if (!cx.by_skin) classes_from_template(cx, cx.fitted);
    // Fit quality: distances from the fitted template to the character's surface of the same
    // class, torso and limbs apart (every vertex, no gating), and back.
    double ss[2] = {0, 0};
    size_t ns[2] = {0, 0};
    for (size_t v = 0; v < cx.TV; ++v) {
        const uint8_t k = cx.tpl_vclass[v];
        if (ch_grid[k].empty()) continue;
        const double d = ch_grid[k].closest(&cx.fitted[v * 3]).distance;
        const int part = k == (uint8_t)BodyClass::Torso ? 0 : 1;
        ss[part] += d * d, ++ns[part];
    }
    rep.fit_rms_mm = std::sqrt(ss[0] / std::max<size_t>(1, ns[0])) * 1e3;
    rep.limb_fit_rms_mm = std::sqrt(ss[1] / std::max<size_t>(1, ns[1])) * 1e3;
    rep.fit_reverse_rms_mm = c.n_rev ? std::sqrt(c.sq_rev / c.n_rev) * 1e3 : 0.0;
    rep.proxy_rest_volume_l = triangle_mesh_volume_l(cx.fitted, T);
    return {};
}

}  // namespace pneuma::baker::bake
