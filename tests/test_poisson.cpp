// The baker's Poisson solver (poisson.hpp) as a per-frame solve: the caller's-scratch form gives
// the least-squares displacement (checked against the energy's own gradient, not against the
// solver), the same bits as the allocating form, and no allocation once its scratch is sized.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "alloc_counter.hpp"
#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/poisson.hpp"

using namespace pneuma::baker;

TEST_CASE("poisson: the scratch solve is the least-squares displacement, holds its fixed vertices and allocates nothing after its first call") {
    // The synthetic humanoid: several closed parts (so several components), feet anchored, and
    // here the vertices of one side held fixed, so components with and without fixed vertices.
    const BreathingModelView m = make_synthetic_model();
    const size_t V = m.vertices.size() / 3, T = m.triangles.size() / 3;
    std::vector<uint32_t> fixed;
    std::vector<bool> is_fixed(V, false);
    for (uint32_t v = 0; v < V; ++v)
        if (m.vertices[v * 3] > 0.45f) fixed.push_back(v), is_fixed[v] = true;
    REQUIRE(!fixed.empty());
    REQUIRE(fixed.size() < V / 2);
    DisplacementPoisson P;
    REQUIRE(P.init(m.vertices, m.triangles, m.anchor, fixed));

    // Matrices that no displacement field matches exactly: a component's field plus a
    // per-triangle perturbation.
    std::vector<double> G(T * 9);
    for (size_t i = 0; i < G.size(); ++i) G[i] = m.gradients[0][i] + 0.05 * std::sin(0.37 * double(i));

    std::vector<double> scratch, u(V * 3), reference;
    P.solve(G.data(), u.data(), scratch);
    P.solve(G.data(), reference);
    REQUIRE(reference.size() == u.size());
    CHECK(std::equal(u.begin(), u.end(), reference.begin()));

    // Optimality: the gradient of E(u) = sum over every triangle edge (a -> b) of
    // |u_b - u_a - G_t (x_b - x_a)|^2 vanishes at every vertex that is not held. (Anchoring
    // translates whole components, which leaves every edge difference, so E, unchanged.)
    std::vector<double> grad(V * 3, 0.0);
    double scale = 0;
    for (size_t t = 0; t < T; ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.triangles[t * 3 + k], b = m.triangles[t * 3 + (k + 1) % 3];
            for (int r = 0; r < 3; ++r) {
                double ge = 0;
                for (int c = 0; c < 3; ++c) ge += G[t * 9 + r * 3 + c] * ((double)m.vertices[b * 3 + c] - m.vertices[a * 3 + c]);
                const double res = u[b * 3 + r] - u[a * 3 + r] - ge;
                grad[b * 3 + r] += res, grad[a * 3 + r] -= res;
                scale = std::max(scale, std::fabs(ge));
            }
        }
    double worst = 0, held = 0;
    for (size_t v = 0; v < V; ++v)
        for (int r = 0; r < 3; ++r) {
            if (is_fixed[v])
                held = std::max(held, std::fabs(u[v * 3 + r]));
            else
                worst = std::max(worst, std::fabs(grad[v * 3 + r]));
        }
    MESSAGE("largest energy gradient " << worst << " (edge targets up to " << scale << "), fixed vertices moved " << held);
    CHECK(scale > 1e-3);
    CHECK(worst <= 1e-9 * scale);
    CHECK(held == 0.0);

    // Later frames: new matrices, the same scratch, no allocation.
    for (size_t i = 0; i < G.size(); ++i) G[i] *= -0.5;
    pneuma_test::AllocationScope scope;
    P.solve(G.data(), u.data(), scratch);
    CHECK(scope.stop() == 0);
    P.solve(G.data(), reference);
    CHECK(std::equal(u.begin(), u.end(), reference.begin()));
}
