// Every SIMD kernel set equals the scalar reference on random and edge inputs.
// Stated bound: |simd - scalar| <= 1e-6 * (sum_m |w_m| * max_abs_m + |rest|) (+1e-12) per coordinate.
// SSE2 keeps the scalar's multiply-then-add order and is bit-identical; AVX2, AVX-512 and NEON
// fuse the multiply-add, which differs by at most one rounding per basis.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "support.hpp"

using namespace pneuma_test;

namespace {

double tol(const Asset& a, const float* w, uint32_t k) {
    double s = 0;
    for (uint32_t i = 0; i < k; ++i) s += std::fabs(w[i]) * std::max(a.baked.basis_info[i].max_abs_m, 0.1f);
    return 1e-6 * s + 1e-12;
}

struct IsaGuard {
    ~IsaGuard() { pn_set_isa(PN_ISA_AUTO); }
};

std::vector<pn_isa> simd_isas() {
    std::vector<pn_isa> out;
    for (pn_isa i : {PN_ISA_SSE2, PN_ISA_AVX2, PN_ISA_AVX512, PN_ISA_NEON, PN_ISA_WASM_SIMD128})
        if (pn_isa_supported(i)) out.push_back(i);
    return out;
}

}  // namespace

TEST_CASE("kernel sets present in this build") {
    CHECK(pn_isa_supported(PN_ISA_SCALAR));
    MESSAGE("active kernels: " << std::string(pn_isa_name(pn_active_isa())) << "; SIMD sets tested: " << simd_isas().size());
#if defined(__x86_64__) && !defined(PNEUMA_TEST_NO_SIMD)
    CHECK(pn_isa_supported(PN_ISA_SSE2));
    if (!pn_isa_supported(PN_ISA_AVX512))
        MESSAGE("this CPU has no AVX-512 F+BW+VL: the AVX-512 kernel set is skipped (not tested here)");
    else
        CHECK(pn_active_isa() == PN_ISA_AVX512);  // detection prefers the widest set
#endif
    CHECK(pn_set_isa((pn_isa)77) == PN_ERROR_INVALID_ARGUMENT);
}

TEST_CASE("SIMD equals scalar: edge counts, unaligned buffers, batch, LOD, normals, both storages") {
    IsaGuard guard;
    const auto isas = simd_isas();
    if (isas.empty()) MESSAGE("no SIMD kernel set in this build (PNEUMA_NO_SIMD): scalar only");
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
        for (uint32_t affected : {0u, 1u, 3u, 15u, 16u, 17u, 31u, 32u, 33u, 63u, 64u, 65u, 129u, 1000u}) {
            Asset a;
            REQUIRE(make_random_asset(a, 1200, affected, 7, storage, affected * 31 + storage));
            const uint32_t M = 7, N = 1200, A = affected;
            CHECK(pn_baked_affected_count(&a.baked) == A);
            for (float s : {-0.5f, 0.f, 0.33f, 1.f, 2.f})
                for (float v : {-5.f, -1.f, 0.7f, 3.f, 9.f}) {
                    std::vector<float> w(M);
                    REQUIRE(pn_weights(&a.baked, s, v, w.data(), M) == PN_OK);
                    for (uint32_t k : {M, 3u, 0u}) {
                        const double t = tol(a, w.data(), k);
                        // reference: scalar
                        REQUIRE(pn_set_isa(PN_ISA_SCALAR) == PN_OK);
                        std::vector<float> ref_sparse(size_t(A) * 3 + 1), ref_dense(size_t(N) * 3 + 1), ref_n(size_t(N) * 3);
                        REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), k, 0, ref_sparse.data(), 12, A) == PN_OK);
                        pn_eval_job job{&a.baked, w.data(), k, 0, a.rest.data(), 12, ref_dense.data(), 12, N};
                        REQUIRE(pn_evaluate(&job) == PN_OK);
                        pn_eval_job jn{&a.baked, w.data(), k, PN_EVAL_NORMALS, nullptr, 0, ref_n.data(), 12, N};
                        REQUIRE(pn_evaluate(&jn) == PN_OK);
                        for (pn_isa isa : isas) {
                            const std::string isa_name = pn_isa_name(isa);
        CAPTURE(isa_name);
                            CAPTURE(affected);
                            CAPTURE(k);
                            REQUIRE(pn_set_isa(isa) == PN_OK);
                            // unaligned: start one float into the buffer
                            std::vector<float> sp(size_t(A) * 3 + 1), de(size_t(N) * 3 + 1), nn(size_t(N) * 3);
                            REQUIRE(pn_evaluate_sparse(&a.baked, w.data(), k, 0, sp.data() + 1, 12, A) == PN_OK);
                            pn_eval_job j2{&a.baked, w.data(), k, 0, a.rest.data(), 12, de.data() + 1, 12, N};
                            REQUIRE(pn_evaluate(&j2) == PN_OK);
                            pn_eval_job j3{&a.baked, w.data(), k, PN_EVAL_NORMALS, nullptr, 0, nn.data(), 12, N};
                            REQUIRE(pn_evaluate(&j3) == PN_OK);
                            double e = 0;
                            for (size_t x = 0; x < size_t(A) * 3; ++x) e = std::max(e, (double)std::fabs(sp[x + 1] - ref_sparse[x]));
                            CHECK(e <= t);
                            // rest + delta: the bound also covers rounding of the rest position (0.5 m here)
                            double ed = 0;
                            for (size_t x = 0; x < size_t(N) * 3; ++x) ed = std::max(ed, (double)std::fabs(de[x + 1] - ref_dense[x]));
                            CHECK(ed <= t + 1e-6 * 0.5);
                            double en = 0;
                            for (size_t x = 0; x < size_t(N) * 3; ++x) en = std::max(en, (double)std::fabs(nn[x] - ref_n[x]));
                            CHECK(en <= 100 * t);
                        }
                    }
                }
            // batch: group sizes 1..37 on every kernel set vs scalar single calls
            for (uint32_t npc : {1u, 2u, 4u, 5u, 9u, 37u}) {  // 37: chunks of 16 NPCs + a partial group
                std::vector<float> ws(size_t(npc) * M);
                for (uint32_t n = 0; n < npc; ++n) pn_weights(&a.baked, n * 0.13f, n * 0.4f - 1.f, &ws[n * M], M);
                REQUIRE(pn_set_isa(PN_ISA_SCALAR) == PN_OK);
                std::vector<float> ref(size_t(npc) * A * 3);
                for (uint32_t n = 0; n < npc; ++n)
                    pn_evaluate_sparse(&a.baked, &ws[n * M], M, 0, ref.data() + size_t(n) * A * 3, 12, A);
                for (pn_isa isa : isas) {
                    REQUIRE(pn_set_isa(isa) == PN_OK);
                    std::vector<float> out(size_t(npc) * A * 3 + 1);
                    REQUIRE(pn_evaluate_batch(&a.baked, ws.data(), M, M, npc, out.data() + 1, 12, size_t(A) * 12) == PN_OK);
                    double e = 0;
                    for (size_t x = 0; x < ref.size(); ++x) e = std::max(e, (double)std::fabs(out[x + 1] - ref[x]));
                    CHECK(e <= tol(a, &ws[0], M) * 10);
                }
            }
        }
}

TEST_CASE("collapsed A + v B: SIMD equals scalar for every tail length") {
    IsaGuard guard;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (size_t n : {0u, 1u, 3u, 7u, 8u, 15u, 16u, 17u, 33u, 1001u}) {
        std::vector<float> a(n + 1), b(n + 1), ref(n + 1), out(n + 2);
        for (size_t i = 0; i <= n; ++i) a[i] = u(rng), b[i] = u(rng);
        pn_set_isa(PN_ISA_SCALAR);
        pn_evaluate_collapsed(a.data() + 1, b.data() + 1, 0.75f, ref.data(), n);
        for (pn_isa isa : simd_isas()) {
            pn_set_isa(isa);
            out.back() = 42.f;
            pn_evaluate_collapsed(a.data() + 1, b.data() + 1, 0.75f, out.data() + 1, n);
            for (size_t i = 0; i < n; ++i) CHECK(std::fabs(out[i + 1] - ref[i]) <= 1e-6f);
            CHECK(out.back() == 42.f);  // nothing written past the end
        }
    }
}
