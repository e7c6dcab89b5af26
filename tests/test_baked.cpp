// Write -> load -> evaluate round trips against a double-precision reference.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "support.hpp"

using namespace pneuma_test;
using pneuma::baker::SyntheticAssetOptions;

namespace {

// Bound on |evaluated - exact| per coordinate: quantization (scale/2 per basis at unit weight),
// the sparsity tolerance for dropped vertices, and float rounding.
double bound(const Asset& a, const float* w, uint32_t k) {
    double q = 0, mag = 0;
    for (uint32_t i = 0; i < k; ++i) {
        q += std::fabs(w[i]) * (a.baked.info->storage == PN_STORAGE_INT16 ? a.baked.basis_info[i].scale * 0.5 : 0.0);
        mag += std::fabs(w[i]) * a.baked.basis_info[i].max_abs_m;
    }
    return q + 1e-5 /* sparsity tolerance */ + 4e-7 * mag + 1e-9;
}

}  // namespace

TEST_CASE("round trip: int16 and float32 against the double reference, dense and sparse") {
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32}) {
        Asset a;
        SyntheticAssetOptions o;
        o.vertex_count = 2000;
        REQUIRE(build(a, o, storage));
        const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked);
        CHECK(M == o.basis_count);
        CHECK(N == 2000);
        CHECK(pn_baked_affected_count(&a.baked) > 0);
        CHECK(pn_baked_affected_count(&a.baked) < N);
        if (storage == PN_STORAGE_INT16) CHECK(a.baked.info->max_error_m > 0);
        std::vector<float> w(M), out(size_t(N) * 3);
        double worst_ratio = 0;
        for (float s : {0.f, 0.37f, 1.f})
            for (float v : {-1.f, 0.5f, 3.f}) {
                REQUIRE(pn_weights(&a.baked, s, v, w.data(), M) == PN_OK);
                pn_eval_job job{&a.baked, w.data(), M, 0, nullptr, 0, out.data(), 12, N};
                REQUIRE(pn_evaluate(&job) == PN_OK);
                const std::vector<double> ref = reference_delta(a, w.data(), M);
                const double b = bound(a, w.data(), M);
                double err = 0;
                for (size_t x = 0; x < out.size(); ++x) err = std::max(err, std::fabs(out[x] - ref[x]));
                CHECK(err <= b);
                worst_ratio = std::max(worst_ratio, err / b);
                // The stored quantization bound holds: per coordinate <= sum |w| * max_error_m (+ rounding).
                if (storage == PN_STORAGE_INT16) {
                    double sumw = 0;
                    for (float x : w) sumw += std::fabs(x);
                    CHECK(err <= sumw * a.baked.info->max_error_m + 1e-5 + 1e-6);
                }
            }
        MESSAGE("storage " << storage << ": worst error / bound = " << worst_ratio);
    }
}

TEST_CASE("weights: knots are interpolated exactly, s and v clamp to the control range") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 300;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked);
    std::vector<float> w(M), w2(M);
    const auto& order = a.stats.basis_order;
    for (uint32_t k = 0; k < a.raw.s_knots; ++k) {
        const float s = (float)k / (a.raw.s_knots - 1);
        REQUIRE(pn_weights(&a.baked, s, 2.f, w.data(), M) == PN_OK);
        for (uint32_t i = 0; i < M; ++i) {
            const float* knot = &a.raw.table[(size_t(k) * M + order[i]) * 2];
            CHECK(w[i] == doctest::Approx(knot[0] + 2.f * knot[1]).epsilon(1e-5));
        }
    }
    // linear in v for fixed s
    std::vector<float> w0(M), w1(M);
    pn_weights(&a.baked, 0.42f, 0.f, w0.data(), M);
    pn_weights(&a.baked, 0.42f, 1.f, w1.data(), M);
    pn_weights(&a.baked, 0.42f, 2.5f, w.data(), M);
    for (uint32_t i = 0; i < M; ++i) CHECK(w[i] == doctest::Approx(w0[i] + 2.5f * (w1[i] - w0[i])).epsilon(1e-4));
    // clamping
    pn_weights(&a.baked, -3.f, 10.f, w.data(), M);
    pn_weights(&a.baked, 0.f, 3.f, w2.data(), M);
    for (uint32_t i = 0; i < M; ++i) CHECK(w[i] == w2[i]);
    CHECK(pn_weights(&a.baked, NAN, 0.f, w.data(), M) == PN_ERROR_BAD_VALUE);
    CHECK(pn_weights(&a.baked, 0.f, 0.f, w.data(), M - 1) == PN_ERROR_BUFFER_TOO_SMALL);
}

TEST_CASE("bicubic table: knots exact, smooth between") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 300;
    o.v_knots = 5;
    REQUIRE(build(a, o));
    CHECK(a.baked.table->kind == PN_TABLE_BICUBIC);
    const uint32_t M = pn_baked_basis_count(&a.baked);
    std::vector<float> w(M);
    for (uint32_t k = 0; k < a.raw.s_knots; k += 3)
        for (uint32_t j = 0; j < a.raw.v_knots; ++j) {
            const float s = (float)k / (a.raw.s_knots - 1), v = -1.f + 4.f * j / (a.raw.v_knots - 1);
            REQUIRE(pn_weights(&a.baked, s, v, w.data(), M) == PN_OK);
            for (uint32_t i = 0; i < M; ++i)
                CHECK(w[i] == doctest::Approx(a.raw.table[(size_t(k) * a.raw.v_knots + j) * M + a.stats.basis_order[i]]).epsilon(1e-4));
        }
}

TEST_CASE("bicubic table: collapse is the least-squares line over the v range, exact for a table linear in v") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 300;
    o.v_knots = 5;
    REQUIRE(build(a, o));
    REQUIRE(a.baked.table->kind == PN_TABLE_BICUBIC);
    const uint32_t M = pn_baked_basis_count(&a.baked), A = pn_baked_affected_count(&a.baked);
    std::vector<float> ca(size_t(A) * 3), cb(ca.size()), d(ca.size()), w(M);
    for (float s : {0.f, 0.37f, 1.f}) {
        CAPTURE(s);
        REQUIRE(pn_collapse(&a.baked, s, M, ca.data(), cb.data(), A) == PN_OK);
        // Least squares: the residual r(v) = delta(s, v) - (A + v B) is orthogonal to 1 and to
        // v - vc over [v_min, v_max] (midpoint rule, 4000 samples), and the line beats others.
        const int n = 4000;
        const double lo = a.raw.v_min, hi = a.raw.v_max, vc = 0.5 * (lo + hi);
        std::vector<double> r0(ca.size(), 0.0), r1(ca.size(), 0.0), e_fit(ca.size(), 0.0), e_other(ca.size(), 0.0);
        double peak = 0;
        for (int i = 0; i < n; ++i) {
            const double v = lo + (hi - lo) * (i + 0.5) / n;
            REQUIRE(pn_weights(&a.baked, s, (float)v, w.data(), M) == PN_OK);
            REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), M, 0, d.data(), 12, A) == PN_OK);
            for (size_t x = 0; x < d.size(); ++x) {
                const double r = d[x] - (ca[x] + v * cb[x]);
                r0[x] += r / n, r1[x] += r * (v - vc) / n;
                e_fit[x] += r * r;
                const double r2 = d[x] - (1.02 * ca[x] + v * 0.98 * cb[x]);
                e_other[x] += r2 * r2;
                peak = std::max(peak, std::fabs((double)d[x]));
            }
        }
        REQUIRE(peak > 1e-4);
        for (size_t x = 0; x < d.size(); ++x) {
            CHECK(std::fabs(r0[x]) <= 2e-5 * peak);
            CHECK(std::fabs(r1[x]) <= 2e-5 * peak);
            CHECK(e_fit[x] <= e_other[x] * (1 + 1e-6) + 1e-18);
        }
    }
    // A bicubic table whose knot values are linear in v: Catmull-Rom reproduces lines, so the
    // collapse equals the evaluation at every v in the range.
    const uint32_t S = a.raw.s_knots, V = a.raw.v_knots, Mm = (uint32_t)a.raw.bases.size();
    for (uint32_t k = 0; k < S; ++k)
        for (uint32_t j = 0; j < V; ++j)
            for (uint32_t m = 0; m < Mm; ++m) {
                const float v = a.raw.v_min + (a.raw.v_max - a.raw.v_min) * j / (V - 1);
                a.raw.table[(size_t(k) * V + j) * Mm + m] = 0.3f * std::sin(1.f + k + 2.f * m) + v * 0.2f * std::cos(0.5f * k + m);
            }
    std::vector<uint8_t> bytes;
    REQUIRE(pneuma::baker::write_baked(a.raw, {}, bytes, &a.stats));
    a.bytes = pneuma::baker::AlignedBytes(bytes.data(), bytes.size());
    REQUIRE(pn_baked_load(a.bytes.data(), a.bytes.size(), &a.baked) == PN_OK);
    const uint32_t A2 = pn_baked_affected_count(&a.baked);
    ca.resize(size_t(A2) * 3), cb.resize(ca.size()), d.resize(ca.size());
    std::vector<float> dc(ca.size());
    REQUIRE(pn_collapse(&a.baked, 0.6f, M, ca.data(), cb.data(), A2) == PN_OK);
    for (float v : {-0.7f, 2.3f}) {
        REQUIRE(pn_weights(&a.baked, 0.6f, v, w.data(), M) == PN_OK);
        REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), M, 0, d.data(), 12, A2) == PN_OK);
        pn_evaluate_collapsed(ca.data(), cb.data(), v, dc.data(), dc.size());
        for (size_t x = 0; x < d.size(); ++x) CHECK(dc[x] == doctest::Approx(d[x]).epsilon(1e-4).scale(1e-3));
    }
}

TEST_CASE("dense with rest positions, sparse, first-K, collapse and batch agree") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 1500;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked),
                   A = pn_baked_affected_count(&a.baked);
    std::vector<float> w(M);
    pn_weights(&a.baked, 0.7f, 1.2f, w.data(), M);

    // dense deltas, stride 16 (float4 vertex buffers)
    std::vector<float> dense(size_t(N) * 4, -7.f);
    pn_eval_job job{&a.baked, w.data(), M, 0, nullptr, 0, dense.data(), 16, N};
    REQUIRE(pn_evaluate(&job) == PN_OK);
    // rest + delta
    std::vector<float> pos(size_t(N) * 3);
    pn_eval_job job2{&a.baked, w.data(), M, 0, a.rest.data(), 12, pos.data(), 12, N};
    REQUIRE(pn_evaluate(&job2) == PN_OK);
    for (uint32_t v = 0; v < N; ++v)
        for (int c = 0; c < 3; ++c) CHECK(pos[v * 3 + c] == doctest::Approx(a.rest[v * 3 + c] + dense[v * 4 + c]).epsilon(1e-6));
    for (uint32_t v = 0; v < N; ++v) CHECK(dense[v * 4 + 3] == -7.f);  // stride padding untouched

    // sparse equals dense at the affected indices
    std::vector<uint32_t> idx(A);
    CHECK(pn_baked_affected_indices(&a.baked, idx.data(), A) == A);
    std::vector<float> sparse(size_t(A) * 3);
    REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), M, 0, sparse.data(), 12, A) == PN_OK);
    size_t nonzero_outside = 0;
    std::vector<char> affected(N, 0);
    for (uint32_t i = 0; i < A; ++i) {
        affected[idx[i]] = 1;
        for (int c = 0; c < 3; ++c) CHECK(sparse[i * 3 + c] == dense[idx[i] * 4 + c]);
    }
    for (uint32_t v = 0; v < N; ++v)
        if (!affected[v] && (dense[v * 4] != 0 || dense[v * 4 + 1] != 0 || dense[v * 4 + 2] != 0)) ++nonzero_outside;
    CHECK(nonzero_outside == 0);

    // first-K: error against the full evaluation never exceeds the stored LOD error
    for (uint32_t k = 0; k <= M; ++k) {
        std::vector<float> part(size_t(A) * 3);
        REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), k, 0, part.data(), 12, A) == PN_OK);
        double worst = 0;
        for (uint32_t i = 0; i < A; ++i) {
            double d2 = 0;
            for (int c = 0; c < 3; ++c) d2 += std::pow(double(part[i * 3 + c]) - sparse[i * 3 + c], 2);
            worst = std::max(worst, std::sqrt(d2));
        }
        CHECK(worst * 1000.0 <= pn_baked_lod_error_mm(&a.baked, k) + 0.01);
        if (k > 0) CHECK(pn_baked_lod_error_mm(&a.baked, k) <= pn_baked_lod_error_mm(&a.baked, k - 1) + 1e-6f);
    }
    CHECK(pn_baked_lod_error_mm(&a.baked, M) == 0.f);
    CHECK(pn_baked_lod_for_error(&a.baked, 1e9f) == 0);
    CHECK(pn_baked_lod_for_error(&a.baked, 0.f) <= M);

    // collapse: A + v B equals evaluation at (s, v)
    std::vector<float> ca(size_t(A) * 3), cb(size_t(A) * 3), cv(size_t(A) * 3);
    REQUIRE(pn_collapse(&a.baked, 0.7f, M, ca.data(), cb.data(), A) == PN_OK);
    pn_evaluate_collapsed(ca.data(), cb.data(), 1.2f, cv.data(), cv.size());
    for (size_t x = 0; x < cv.size(); ++x) CHECK(cv[x] == doctest::Approx(sparse[x]).epsilon(1e-4).scale(1e-3));

    // batch of 7 (not a multiple of the group) equals single calls
    const uint32_t npc = 7;
    std::vector<float> ws(size_t(npc) * M), outb(size_t(npc) * A * 3);
    for (uint32_t n = 0; n < npc; ++n) pn_weights(&a.baked, n / 6.f, -1.f + n * 0.6f, &ws[n * M], M);
    REQUIRE(pn_evaluate_batch(&a.baked, ws.data(), M, M, npc, outb.data(), 12, size_t(A) * 12) == PN_OK);
    std::vector<float> dense_b(size_t(npc) * N * 3);
    REQUIRE(pn_evaluate_batch_dense(&a.baked, ws.data(), M, M, npc, a.rest.data(), 12, dense_b.data(), 12, size_t(N) * 12) == PN_OK);
    for (uint32_t n = 0; n < npc; ++n) {
        std::vector<float> single(size_t(A) * 3), sdense(size_t(N) * 3);
        pn_evaluate_sparse(&a.baked, &ws[n * M], M, 0, single.data(), 12, A);
        for (size_t x = 0; x < single.size(); ++x) CHECK(outb[n * A * 3 + x] == doctest::Approx(single[x]).epsilon(1e-5).scale(1e-6));
        pn_eval_job j{&a.baked, &ws[n * M], M, 0, a.rest.data(), 12, sdense.data(), 12, N};
        pn_evaluate(&j);
        for (size_t x = 0; x < sdense.size(); ++x) CHECK(dense_b[n * N * 3 + x] == doctest::Approx(sdense[x]).epsilon(1e-5).scale(1e-6));
    }
}

TEST_CASE("normal bases evaluate like the position bases") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 800;
    o.normals = true;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked);
    std::vector<float> w(M), out(size_t(N) * 3);
    pn_weights(&a.baked, 0.3f, 2.f, w.data(), M);
    pn_eval_job job{&a.baked, w.data(), M, PN_EVAL_NORMALS, nullptr, 0, out.data(), 12, N};
    REQUIRE(pn_evaluate(&job) == PN_OK);
    const std::vector<double> ref = reference_delta(a, w.data(), M, true);
    double err = 0, qb = 0;
    for (uint32_t i = 0; i < M; ++i) qb += std::fabs(w[i]) * a.baked.basis_info[i].normal_scale * 0.5;
    for (size_t x = 0; x < out.size(); ++x) {
        // normals of vertices dropped by sparsification are not evaluated: skip where position is 0
        if (ref[x] == 0) continue;
        err = std::max(err, std::fabs(out[x] - ref[x]));
    }
    CHECK(err <= qb + 1e-3);
}

TEST_CASE("pose: unit quaternions, linear rotation vector, gender blend, intensity") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 200;
    o.joint_count = 5;
    REQUIRE(build(a, o));
    const uint32_t J = pn_baked_joint_count(&a.baked);
    REQUIRE(J == 5);
    CHECK(std::string(pn_baked_joint_name(&a.baked, 0)) == "spine");
    CHECK(pn_baked_find_joint(&a.baked, "neck") == 3);
    CHECK(pn_baked_find_joint(&a.baked, "tail") == -1);
    CHECK(pn_baked_joint_name(&a.baked, J) == nullptr);
    std::vector<float> q(J * 4), q0(J * 4), qf(J * 4), qi(J * 4);
    REQUIRE(pn_pose(&a.baked, 0.5f, 2.f, 0.f, 1.f, q.data(), J) == PN_OK);
    pn_pose(&a.baked, 0.5f, 0.f, 0.f, 1.f, q0.data(), J);
    pn_pose(&a.baked, 0.5f, 2.f, 1.f, 1.f, qf.data(), J);
    pn_pose(&a.baked, 0.5f, 2.f, 0.f, 0.5f, qi.data(), J);
    for (uint32_t j = 0; j < J; ++j) {
        const float* r = &q[j * 4];
        CHECK(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]) == doctest::Approx(1.f).epsilon(1e-6));
        CHECK(q0[j * 4 + 3] == doctest::Approx(1.f));  // identity at v = 0 (zero intercept)
        // angle = |coef0 + v coef1|
        const auto& c = a.raw.joints[j].coef[0];
        const double rx = c[0][0] + 2.0 * c[1][0], ry = c[0][1] + 2.0 * c[1][1], rz = c[0][2] + 2.0 * c[1][2];
        const double angle = std::sqrt(rx * rx + ry * ry + rz * rz);
        CHECK(2.0 * std::acos(std::min(1.0, (double)r[3])) == doctest::Approx(angle).epsilon(1e-3));
        CHECK(2.0 * std::acos(std::min(1.0, (double)qi[j * 4 + 3])) == doctest::Approx(angle * 0.5).epsilon(1e-3));
    }
    CHECK(std::fabs(qf[3]) < std::fabs(q[3]) + 1e-7f);  // women rock more in the synthetic asset
    CHECK(pn_pose(&a.baked, 0.5f, 2.f, 0.f, 1.f, q.data(), J - 1) == PN_ERROR_BUFFER_TOO_SMALL);
}

TEST_CASE("argument validation returns codes, never crashes") {
    Asset a;
    SyntheticAssetOptions o;
    o.vertex_count = 200;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked);
    std::vector<float> w(M, 1.f), out(size_t(N) * 3);
    pn_eval_job job{&a.baked, w.data(), M, 0, nullptr, 0, out.data(), 12, N};
    CHECK(pn_evaluate(nullptr) == PN_ERROR_NULL_ARGUMENT);
    job.k = M + 1;
    CHECK(pn_evaluate(&job) == PN_ERROR_INVALID_ARGUMENT);
    job.k = M;
    job.out_stride = 8;
    CHECK(pn_evaluate(&job) == PN_ERROR_INVALID_ARGUMENT);
    job.out_stride = 12;
    job.out_count = N - 1;
    CHECK(pn_evaluate(&job) == PN_ERROR_BUFFER_TOO_SMALL);
    job.out_count = N;
    job.flags = PN_EVAL_NORMALS;  // asset has no normals
    CHECK(pn_evaluate(&job) == PN_ERROR_INVALID_ARGUMENT);
    job.flags = 0;
    w[3] = NAN;
    CHECK(pn_evaluate(&job) == PN_ERROR_BAD_VALUE);
    w[3] = 0;
    CHECK(pn_evaluate(&job) == PN_OK);
    job.k = 0;  // zero bases: all deltas zero
    REQUIRE(pn_evaluate(&job) == PN_OK);
    CHECK(*std::max_element(out.begin(), out.end()) == 0.f);
    CHECK(pn_evaluate_batch(&a.baked, w.data(), M, M, 0, nullptr, 12, 0) == PN_OK);
    CHECK(pn_evaluate_batch(&a.baked, w.data(), M - 1, M, 2, out.data(), 12, 12 * 200) == PN_ERROR_INVALID_ARGUMENT);
}
