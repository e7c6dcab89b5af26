// The bases as displacement fields on a mesh of the template's topology.
//  - Exact path: the Poisson solve of each G_m on the character's own triangles, the parts
//    breathing leaves still held (held_template_vertices).
//  - Transfer path: the template's own fields U_m (the same held solve on the template,
//    learned_view.cpp) carried onto the template fitted to the character, each vertex's field
//    turned by the rotation that takes its template normal to its fitted normal and scaled by
//    the height ratio; transfer.cpp then carries them onto the character's vertices. (A Poisson
//    solve of G_m on the fitted template, deformation transfer without per-triangle rotations,
//    gives weak, diffuse fields on stylised torsos: on CesiumMan's box-like chest it needed
//    3-7 times the model's weights and the calibration did not converge.)
#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "context.hpp"
#include "pneuma/baker/poisson.hpp"

namespace pneuma::baker::bake {

namespace {

Status poisson_fields(Context& cx, const std::vector<float>& mesh, Fields& out) {
    const BreathingModelView& m = cx.model;
    std::vector<uint32_t> fixed;
    for (size_t v = 0; v < cx.TV; ++v)
        if (cx.tpl_held[v]) fixed.push_back((uint32_t)v);
    DisplacementPoisson P;
    if (Status s = P.init(mesh, m.triangles, m.anchor, fixed); !s) return Status::error(cx.at + s.message());
    out.assign(cx.M, std::vector<float>(cx.TV * 3));
    std::vector<double> g(cx.TT * 9), u;
    for (uint32_t b = 0; b < cx.M; ++b) {
        if (cx.cancelled(0.35f + 0.15f * b / cx.M, "poisson")) return cx.cancel();
        for (size_t i = 0; i < g.size(); ++i) g[i] = m.gradients[b][i];
        P.solve(g.data(), u);
        for (size_t i = 0; i < u.size(); ++i) out[b][i] = (float)u[i];
    }
    return {};
}

std::vector<glm::dvec3> vertex_normals(const std::vector<float>& x, const std::vector<uint32_t>& tri, size_t V) {
    std::vector<glm::dvec3> n(V, glm::dvec3(0));
    auto p = [&](uint32_t i) { return glm::dvec3(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]); };
    for (size_t t = 0; t + 2 < tri.size(); t += 3) {
        const glm::dvec3 f = glm::cross(p(tri[t + 1]) - p(tri[t]), p(tri[t + 2]) - p(tri[t]));
        for (int k = 0; k < 3; ++k) n[tri[t + k]] += f;
    }
    for (auto& q : n) q = glm::length(q) > 0 ? glm::normalize(q) : glm::dvec3(0, 1, 0);
    return n;
}

void transported_fields(Context& cx, Fields& out) {
    const BreathingModelView& m = cx.model;
    const std::vector<glm::dvec3> n0 = vertex_normals(m.vertices, m.triangles, cx.TV), n1 = vertex_normals(cx.fitted, m.triangles, cx.TV);
    out.assign(cx.M, std::vector<float>(cx.TV * 3));
    for (size_t v = 0; v < cx.TV; ++v) {
        const glm::dvec3 ax = glm::cross(n0[v], n1[v]);
        const double sn = glm::length(ax), cs = glm::dot(n0[v], n1[v]);
        const glm::dmat3 R = sn > 1e-9 ? glm::dmat3(glm::rotate(glm::dmat4(1.0), std::atan2(sn, cs), ax / sn)) : glm::dmat3(1.0);
        for (uint32_t b = 0; b < cx.M; ++b) {
            const float* u = &m.displacement[b][v * 3];
            const glm::dvec3 d = R * glm::dvec3(u[0], u[1], u[2]) * cx.scale;
            for (int k = 0; k < 3; ++k) out[b][v * 3 + k] = (float)d[k];
        }
    }
}

}  // namespace

Status solve_bases(Context& cx) {
    BakeReport& rep = cx.out.report;
    if (!cx.exact) {
        transported_fields(cx, cx.fitted_bases);
        rep.notes.push_back("bases: the template's fields U_m carried onto the fitted template (turned with its surface, scaled by the height ratio)");
        return {};
    }
    if (cx.model.gradients.empty()) {
        cx.deltas = cx.model.displacement;
        rep.notes.push_back("the model gives no G_m: its template fields U_m are used as they are");
        return {};
    }
    if (Status s = poisson_fields(cx, cx.ch.positions, cx.deltas); !s) return s;
    rep.notes.push_back(cx.o.hold_extremities ? "bases from Poisson solves of G_m on the character's own triangles, the head, hands and forearms, "
                                                "feet and legs below the crotch held still"
                                              : "bases from Poisson solves of G_m on the character's own triangles");
    return {};
}

}  // namespace pneuma::baker::bake
