// Geometry of the bake: volumes and closest-point grids (the Poisson solve: poisson.cpp).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "closest_point.hpp"
#include "pneuma/baker/bake.hpp"

namespace pneuma::baker {

double triangle_mesh_volume_l(const std::vector<float>& x, const std::vector<uint32_t>& tri) {
    double v = 0;
    for (size_t t = 0; t + 2 < tri.size(); t += 3) {
        const float *a = &x[size_t(tri[t]) * 3], *b = &x[size_t(tri[t + 1]) * 3], *c = &x[size_t(tri[t + 2]) * 3];
        v += (double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) - (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
             (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
    }
    return v / 6.0 * 1000.0;
}

// ---- Closest points --------------------------------------------------------------------

namespace detail {

float closest_on_triangle(const float p[3], const float a[3], const float b[3], const float c[3], float bary[3]) {
    auto sub = [](const float* x, const float* y, float* r) { r[0] = x[0] - y[0], r[1] = x[1] - y[1], r[2] = x[2] - y[2]; };
    auto dot = [](const float* x, const float* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    float ab[3], ac[3], ap[3], bp[3], cp[3];
    sub(b, a, ab), sub(c, a, ac), sub(p, a, ap);
    float u = 1, v = 0, w = 0;  // weights of a, b, c
    const float d1 = dot(ab, ap), d2 = dot(ac, ap);
    sub(p, b, bp);
    const float d3 = dot(ab, bp), d4 = dot(ac, bp);
    sub(p, c, cp);
    const float d5 = dot(ab, cp), d6 = dot(ac, cp);
    const float vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d1 <= 0 && d2 <= 0) {
        u = 1, v = 0, w = 0;
    } else if (d3 >= 0 && d4 <= d3) {
        u = 0, v = 1, w = 0;
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const float t = d1 / (d1 - d3);
        u = 1 - t, v = t, w = 0;
    } else if (d6 >= 0 && d5 <= d6) {
        u = 0, v = 0, w = 1;
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const float t = d2 / (d2 - d6);
        u = 1 - t, v = 0, w = t;
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const float t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        u = 0, v = 1 - t, w = t;
    } else {
        const float den = va + vb + vc;
        if (!(std::fabs(den) > 0)) {
            u = 1, v = 0, w = 0;  // degenerate triangle: its first corner
        } else {
            v = vb / den, w = vc / den, u = 1 - v - w;
        }
    }
    bary[0] = u, bary[1] = v, bary[2] = w;
    float q[3], d[3];
    for (int k = 0; k < 3; ++k) q[k] = u * a[k] + v * b[k] + w * c[k];
    sub(p, q, d);
    return dot(d, d);
}

void TriangleGrid::build(const std::vector<float>* vertices, const std::vector<uint32_t>* triangles, const std::vector<uint32_t>& subset) {
    v_ = vertices, t_ = triangles;
    std::vector<uint32_t> tris = subset;
    if (tris.empty()) {
        tris.resize(triangles->size() / 3);
        std::iota(tris.begin(), tris.end(), 0u);
    }
    count_ = tris.size();
    start_.clear(), items_.clear();
    if (count_ == 0) return;
    const auto& x = *v_;
    const auto& t = *t_;
    float hi[3];
    for (int k = 0; k < 3; ++k) lo_[k] = INFINITY, hi[k] = -INFINITY;
    double edge = 0;
    for (uint32_t tr : tris)
        for (int c = 0; c < 3; ++c) {
            const float* p = &x[size_t(t[tr * 3 + c]) * 3];
            const float* q = &x[size_t(t[tr * 3 + (c + 1) % 3]) * 3];
            for (int k = 0; k < 3; ++k) lo_[k] = std::min(lo_[k], p[k]), hi[k] = std::max(hi[k], p[k]);
            edge += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
        }
    edge /= (double)(tris.size() * 3);
    float ext = std::max({hi[0] - lo_[0], hi[1] - lo_[1], hi[2] - lo_[2], 1e-6f});
    cell_ = std::max((float)edge * 2.f, ext / 128.f);
    for (int k = 0; k < 3; ++k) dim_[k] = std::max(1, std::min(256, (int)std::ceil((hi[k] - lo_[k]) / cell_) + 1));
    const size_t cells = size_t(dim_[0]) * dim_[1] * dim_[2];
    std::vector<std::vector<uint32_t>> bins(cells);
    for (uint32_t tr : tris) {
        float bl[3] = {INFINITY, INFINITY, INFINITY}, bh[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) {
                const float v = x[size_t(t[tr * 3 + c]) * 3 + k];
                bl[k] = std::min(bl[k], v), bh[k] = std::max(bh[k], v);
            }
        int a[3], b[3];
        for (int k = 0; k < 3; ++k) {
            a[k] = std::clamp((int)std::floor((bl[k] - lo_[k]) / cell_), 0, dim_[k] - 1);
            b[k] = std::clamp((int)std::floor((bh[k] - lo_[k]) / cell_), 0, dim_[k] - 1);
        }
        for (int i = a[0]; i <= b[0]; ++i)
            for (int j = a[1]; j <= b[1]; ++j)
                for (int k = a[2]; k <= b[2]; ++k) bins[(size_t(i) * dim_[1] + j) * dim_[2] + k].push_back(tr);
    }
    start_.resize(cells + 1);
    for (size_t c = 0; c < cells; ++c) {
        start_[c] = (uint32_t)items_.size();
        items_.insert(items_.end(), bins[c].begin(), bins[c].end());
    }
    start_[cells] = (uint32_t)items_.size();
}

float TriangleGrid::tri_distance(uint32_t tr, const float p[3], float bary[3]) const {
    const auto& x = *v_;
    const auto& t = *t_;
    return closest_on_triangle(p, &x[size_t(t[tr * 3]) * 3], &x[size_t(t[tr * 3 + 1]) * 3], &x[size_t(t[tr * 3 + 2]) * 3], bary);
}

ClosestHit TriangleGrid::closest(const float p[3]) const {
    ClosestHit h;
    if (count_ == 0) return h;
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::clamp((int)std::floor((p[k] - lo_[k]) / cell_), 0, dim_[k] - 1);
    float best = INFINITY;
    const int maxr = std::max({dim_[0], dim_[1], dim_[2]});
    for (int r = 0; r <= maxr; ++r) {
        // Cells at Chebyshev ring r are at least (r - 1) cells away (p projected onto the grid box).
        const float bound = (float)std::max(0, r - 1) * cell_;
        if (best < INFINITY && bound * bound > best) break;
        for (int i = c[0] - r; i <= c[0] + r; ++i) {
            if (i < 0 || i >= dim_[0]) continue;
            for (int j = c[1] - r; j <= c[1] + r; ++j) {
                if (j < 0 || j >= dim_[1]) continue;
                for (int k = c[2] - r; k <= c[2] + r; ++k) {
                    if (k < 0 || k >= dim_[2]) continue;
                    if (std::max({std::abs(i - c[0]), std::abs(j - c[1]), std::abs(k - c[2])}) != r) continue;
                    const size_t cell = (size_t(i) * dim_[1] + j) * dim_[2] + k;
                    for (uint32_t q = start_[cell]; q < start_[cell + 1]; ++q) {
                        float b[3];
                        const float d = tri_distance(items_[q], p, b);
                        if (d < best || (d == best && (int32_t)items_[q] < h.triangle)) {
                            best = d;
                            h.triangle = (int32_t)items_[q];
                            h.bary[0] = b[0], h.bary[1] = b[1], h.bary[2] = b[2];
                        }
                    }
                }
            }
        }
    }
    h.distance = std::sqrt(best);
    return h;
}

}  // namespace detail
}  // namespace pneuma::baker
