// The weight table w_m(s, v) (paper eq. 8) and the breathing pose E(g, v) (paper eqs. 9-10).
#include "internal.h"

#include <math.h>

namespace {

float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

// Catmull-Rom weights on uniform knots for parameter u in [0, n-1]: fills 4 knot indices and
// coefficients. End tangents use a linearly extrapolated ghost knot (p[-1] = 2 p0 - p1), folded
// into the coefficients, so two knots give plain linear interpolation and the curve passes
// through every knot (the paper's "cubic interpolation" across the type bins).
struct Cubic {
    uint32_t idx[4];
    float c[4];
};

Cubic catmull_rom(float u, uint32_t n) {
    uint32_t i = (uint32_t)u;
    if (i > n - 2) i = n - 2;
    const float t = u - (float)i, t2 = t * t, t3 = t2 * t;
    float c[4] = {0.5f * (-t3 + 2 * t2 - t), 0.5f * (3 * t3 - 5 * t2 + 2), 0.5f * (-3 * t3 + 4 * t2 + t),
                  0.5f * (t3 - t2)};
    Cubic k{};
    for (int j = 0; j < 4; ++j) k.c[j] = 0;
    // knot positions i-1 .. i+2, with ghosts folded in
    const int base = (int)i - 1;
    for (int j = 0; j < 4; ++j) {
        const int q = base + j;
        if (q < 0) {  // 2 p0 - p1
            k.c[1] += 2 * c[j];
            k.c[2] -= c[j];
        } else if (q > (int)n - 1) {  // 2 p[n-1] - p[n-2]
            k.c[2] += 2 * c[j];
            k.c[1] -= c[j];
        } else {
            k.c[j] += c[j];
        }
    }
    for (int j = 0; j < 4; ++j) {
        int q = base + j;
        q = q < 0 ? 0 : (q > (int)n - 1 ? (int)n - 1 : q);
        k.idx[j] = (uint32_t)q;
    }
    return k;
}

Cubic cubic_at(float x, float lo, float hi, uint32_t n) {
    const float u = (clampf(x, lo, hi) - lo) / (hi - lo) * (float)(n - 1);
    return catmull_rom(u, n);
}

}  // namespace

namespace pneuma::detail {

// Intercept a_m(s) and slope b_m(s) of a linear-in-v table.
void table_linear(const pn_baked& b, float s, uint32_t k, float* a, float* slope) {
    const pn_weight_table_header& t = *b.table;
    const Cubic cs = cubic_at(s, t.s_min, t.s_max, t.s_knots);
    const uint32_t M = t.basis_count;
    for (uint32_t m = 0; m < k; ++m) {
        float sa = 0, sb = 0;
        for (int j = 0; j < 4; ++j) {
            const float* knot = b.table_data + ((size_t)cs.idx[j] * M + m) * 2;
            sa += cs.c[j] * knot[0];
            sb += cs.c[j] * knot[1];
        }
        a[m] = sa;
        slope[m] = sb;
    }
}

// Least-squares line a_m + v slope_m through w_m(s, v) over the table's v range [v_min, v_max]
// of a BICUBIC table, for a fixed s: minimises the integral of (w_m(s, v) - a_m - v slope_m)^2
// over v. Each w_m is a cubic in v on every knot interval, so 3-point Gauss-Legendre per
// interval integrates w and v w exactly (degree <= 4). With vc the range centre and L its length:
// slope = (integral of (v - vc) w) / (L^3 / 12), a = (integral of w) / L - slope vc. Because the
// delta is linear in the weights, the same line is the least-squares fit of every vertex's delta.
void table_fit_linear(const pn_baked& b, float s, uint32_t k, float* a, float* slope) {
    const pn_weight_table_header& t = *b.table;
    const Cubic cs = cubic_at(s, t.s_min, t.s_max, t.s_knots);
    const uint32_t M = t.basis_count, n = t.v_knots;
    for (uint32_t m = 0; m < k; ++m) a[m] = slope[m] = 0.f;
    const double lo = t.v_min, hi = t.v_max, L = hi - lo, vc = 0.5 * (lo + hi), h = L / (n - 1);
    static const double node[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
    static const double weight[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    for (uint32_t i = 0; i + 1 < n; ++i)
        for (int q = 0; q < 3; ++q) {
            const double v = lo + h * (i + 0.5 * (1.0 + node[q])), wq = 0.5 * h * weight[q];
            const Cubic cv = cubic_at((float)v, t.v_min, t.v_max, n);
            for (uint32_t m = 0; m < k; ++m) {
                float w = 0;
                for (int x = 0; x < 4; ++x)
                    for (int y = 0; y < 4; ++y) w += cs.c[x] * cv.c[y] * b.table_data[((size_t)cs.idx[x] * n + cv.idx[y]) * M + m];
                a[m] += (float)(wq * w);
                slope[m] += (float)(wq * (v - vc) * w);
            }
        }
    for (uint32_t m = 0; m < k; ++m) {
        slope[m] = (float)(slope[m] / (L * L * L / 12.0));
        a[m] = (float)(a[m] / L - slope[m] * vc);
    }
}

}  // namespace pneuma::detail

extern "C" {

pn_result pn_weights(const pn_baked* b, float s, float v, float* out, uint32_t count) {
    if (!b || !b->table || !out) return PN_ERROR_NULL_ARGUMENT;
    const pn_weight_table_header& t = *b->table;
    const uint32_t M = t.basis_count;
    if (count < M) return PN_ERROR_BUFFER_TOO_SMALL;
    if (isnan(s) || isnan(v)) return PN_ERROR_BAD_VALUE;
    if (t.kind == PN_TABLE_CUBIC_S_LINEAR_V) {
        const float vc = clampf(v, t.v_min, t.v_max);
        const Cubic cs = cubic_at(s, t.s_min, t.s_max, t.s_knots);
        for (uint32_t m = 0; m < M; ++m) {
            float w = 0;
            for (int j = 0; j < 4; ++j) {
                const float* knot = b->table_data + ((size_t)cs.idx[j] * M + m) * 2;
                w += cs.c[j] * (knot[0] + vc * knot[1]);
            }
            out[m] = w;
        }
        return PN_OK;
    }
    const Cubic cs = cubic_at(s, t.s_min, t.s_max, t.s_knots);
    const Cubic cv = cubic_at(v, t.v_min, t.v_max, t.v_knots);
    for (uint32_t m = 0; m < M; ++m) {
        float w = 0;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                w += cs.c[i] * cv.c[j] * b->table_data[((size_t)cs.idx[i] * t.v_knots + cv.idx[j]) * M + m];
        out[m] = w;
    }
    return PN_OK;
}

pn_result pn_pose(const pn_baked* b, float s, float v, float gender, float intensity, float* out_quat, uint32_t count) {
    (void)s;
    if (!b || !b->info || !out_quat) return PN_ERROR_NULL_ARGUMENT;
    const uint32_t J = b->info->joint_count;
    if (count < J) return PN_ERROR_BUFFER_TOO_SMALL;
    if (isnan(v) || isnan(gender) || !isfinite(intensity)) return PN_ERROR_BAD_VALUE;
    const float vc = clampf(v, b->table->v_min, b->table->v_max);
    const float g = clampf(gender, 0.f, 1.f);
    for (uint32_t j = 0; j < J; ++j) {
        float r[3];
        for (int c = 0; c < 3; ++c) {
            const float* m0 = b->pose_coef + ((size_t)0 * J + j) * 6;
            const float* f0 = b->pose_coef + ((size_t)1 * J + j) * 6;
            const float male = m0[c] + vc * m0[3 + c];
            const float female = f0[c] + vc * f0[3 + c];
            r[c] = intensity * (male + g * (female - male));
        }
        // Rotation vector -> unit quaternion (x, y, z, w).
        const float angle = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        const float half = 0.5f * angle;
        // sin(half)/angle, with its series near zero so tiny rotations stay exact
        const float k = angle > 1e-4f ? sinf(half) / angle : 0.5f - angle * angle / 48.f;
        float* q = out_quat + (size_t)j * 4;
        q[0] = r[0] * k;
        q[1] = r[1] * k;
        q[2] = r[2] * k;
        q[3] = cosf(half);
    }
    return PN_OK;
}

}  // extern "C"
