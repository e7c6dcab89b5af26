// The baker's one Poisson solver (SCAPE's last step, paper eq. 4): the displacement field whose
// triangle edges best match given per-triangle 3x3 matrices, on one mesh, factored once (Eigen
// sparse Cholesky, SimplicialLDLT). BreathSCAPE's reconstruction (breathscape.hpp,
// PoissonSolver: positions = rest + the displacement for G_t - I), the bake's exact path and
// the learned model's components (learned_view.cpp) all solve through it.
#pragma once

#include <cstdint>
#include <vector>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Poisson solve of per-triangle matrices on a mesh: displacement u (V x 3) minimising
// sum over triangle edges |u_j - u_i - G_t (x_j - x_i)|^2 (all three edges of every triangle,
// uniform weights; the normal matrix is the edge-count graph Laplacian), each connected
// component holding the centroid of its anchor vertices (or, without any, of its lowest 1% of
// vertices) still. With `fixed` vertices (Dirichlet u = 0, for example the hands, feet and head:
// breathing is a torso effect), a component holding any of them keeps exactly those still
// instead, and the motion the matrices ask for is absorbed by the free vertices between them.
// solve() is const and thread-safe after init.
class DisplacementPoisson {
public:
    DisplacementPoisson();
    ~DisplacementPoisson();
    DisplacementPoisson(const DisplacementPoisson&) = delete;
    DisplacementPoisson& operator=(const DisplacementPoisson&) = delete;
    Status init(const std::vector<float>& vertices, const std::vector<uint32_t>& triangles, const std::vector<uint32_t>& anchor,
                const std::vector<uint32_t>& fixed = {});
    // gradients: T x 9 row-major, in double. out: V x 3.
    void solve(const double* gradients, std::vector<double>& out) const;
    // The same solve into out[V x 3], for a caller that solves every frame: `scratch` holds the
    // right-hand side and is grown on the first call only, so later calls allocate nothing.
    // Thread-safe with one scratch per thread.
    void solve(const double* gradients, double* out, std::vector<double>& scratch) const;
    uint32_t vertex_count() const;

private:
    struct Impl;
    Impl* impl_ = nullptr;
};

}  // namespace pneuma::baker
