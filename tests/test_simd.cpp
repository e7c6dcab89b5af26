// Every SIMD kernel set equals the scalar reference on random and edge inputs, through every
// evaluation entry point (pn_evaluate with and without rest, normals, pn_evaluate_sparse,
// pn_evaluate_batch, pn_evaluate_batch_dense), packed and strided.
// Stated bound (docs/runtime.md): per coordinate |simd - scalar| <= 1e-6 * (sum_m |w_m| * max_abs_m
// + |rest|) (+1e-12), with max_abs_m each basis' own largest |coordinate| (no floor) and |rest| the
// rest coordinate itself. SSE2 keeps the scalar's multiply-then-add order and is bit-identical;
// AVX2, AVX-512 and NEON fuse the multiply-add, which differs by at most one rounding per basis.
// The assets have random rest positions per vertex and coordinate, and bases whose magnitudes
// differ from basis to basis (tests/support.hpp), so a kernel that reads the wrong rest vertex,
// component or stride, or the wrong basis, fails.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "support.hpp"

using namespace pneuma_test;

namespace {

struct IsaGuard {
    ~IsaGuard() { pn_set_isa(PN_ISA_AUTO); }
};

std::vector<pn_isa> simd_isas() {
    std::vector<pn_isa> out;
    for (pn_isa i : {PN_ISA_SSE2, PN_ISA_AVX2, PN_ISA_AVX512, PN_ISA_NEON, PN_ISA_WASM_SIMD128})
        if (pn_isa_supported(i)) out.push_back(i);
    return out;
}

// Largest |coordinate| of each basis in written order, from the raw bases the asset was written
// from (independent of the loaded asset's basis_info).
std::vector<double> magnitudes(const Asset& a, bool normals) {
    std::vector<double> out;
    for (uint32_t i = 0; i < a.raw.bases.size(); ++i) {
        const auto& basis = normals ? a.raw.normal_bases[a.stats.basis_order[i]] : a.raw.bases[a.stats.basis_order[i]];
        double m = 0;
        for (float x : basis) m = std::max(m, (double)std::fabs(x));
        out.push_back(m);
    }
    return out;
}

// sum_m |w_m| * max_abs_m over the first k bases.
double weighted_magnitude(const std::vector<double>& mag, const float* w, uint32_t k) {
    double s = 0;
    for (uint32_t m = 0; m < k; ++m) s += std::fabs(w[m]) * mag[m];
    return s;
}

// The stated bound for one coordinate.
double bound(double weighted, float rest) { return 1e-6 * (weighted + std::fabs(rest)) + 1e-12; }

// `groups` runs of `count` float3 elements: element i of run g at offset + g * group_stride +
// i * stride bytes, in a buffer filled with a sentinel byte, so that every write outside the
// elements shows.
constexpr uint8_t kSentinel = 0xA5;
struct Strided {
    size_t groups, count, stride, group_stride, offset;
    std::vector<uint8_t> bytes;
    Strided(size_t count_, size_t stride_, size_t offset_ = 4, size_t groups_ = 1, size_t group_stride_ = 0)
        : groups(groups_), count(count_), stride(stride_), group_stride(group_stride_ ? group_stride_ : count_ * stride_),
          offset(offset_), bytes(offset_ + groups_ * (group_stride_ ? group_stride_ : count_ * stride_) + 64, kSentinel) {}
    float* data() { return (float*)(bytes.data() + offset); }
    size_t at(size_t g, size_t i) const { return offset + g * group_stride + i * stride; }
    float get(size_t g, size_t i, int c) const {
        float f;
        std::memcpy(&f, &bytes[at(g, i) + 4 * size_t(c)], 4);
        return f;
    }
    void set(size_t g, size_t i, int c, float f) { std::memcpy(&bytes[at(g, i) + 4 * size_t(c)], &f, 4); }
    // Bytes outside the elements that differ from the sentinel.
    size_t touched_outside() const {
        std::vector<uint8_t> inside(bytes.size(), 0);
        for (size_t g = 0; g < groups; ++g)
            for (size_t i = 0; i < count; ++i) std::fill_n(inside.begin() + (ptrdiff_t)at(g, i), 12, 1);
        size_t n = 0;
        for (size_t b = 0; b < bytes.size(); ++b) n += !inside[b] && bytes[b] != kSentinel;
        return n;
    }
};

// Largest |got - ref| / bound over run g (<= 1 passes). ref: count packed float3; rest: the
// rest positions added (packed, count float3) or null.
double worst_ratio(const Strided& got, size_t g, const float* ref, double weighted, const float* rest) {
    double worst = 0;
    for (size_t i = 0; i < got.count; ++i)
        for (int c = 0; c < 3; ++c) {
            const double e = std::fabs((double)got.get(g, i, c) - ref[i * 3 + c]);
            worst = std::max(worst, e / bound(weighted, rest ? rest[i * 3 + c] : 0.f));
        }
    return worst;
}

double worst_ratio(const std::vector<float>& got, size_t got_offset, const float* ref, size_t count, double weighted,
                   const float* rest) {
    double worst = 0;
    for (size_t x = 0; x < count * 3; ++x)
        worst = std::max(worst, std::fabs((double)got[got_offset + x] - ref[x]) / bound(weighted, rest ? rest[x] : 0.f));
    return worst;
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

TEST_CASE("the random assets' bases differ in magnitude, and basis_info's max_abs_m is each basis' own") {
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32}) {
        Asset a;
        REQUIRE(make_random_asset(a, 300, 100, 7, storage, 3 + storage, true, true));
        const std::vector<double> mag = magnitudes(a, false);
        const auto [lo, hi] = std::minmax_element(mag.begin(), mag.end());
        CHECK(*hi > 20 * *lo);  // so a bound floored at one magnitude would be loose for the others
        for (uint32_t m = 0; m < 7; ++m) CHECK(a.baked.basis_info[m].max_abs_m == doctest::Approx(mag[m]).epsilon(1e-3));
        double rest_spread = 0;
        for (size_t x = 3; x < a.rest.size(); ++x) rest_spread = std::max(rest_spread, (double)std::fabs(a.rest[x] - a.rest[x - 3]));
        CHECK(rest_spread > 0.1);  // rest positions differ from vertex to vertex
    }
}

TEST_CASE("SIMD equals scalar: edge counts, unaligned buffers, batch, batch dense, LOD, normals, both storages") {
    IsaGuard guard;
    const auto isas = simd_isas();
    if (isas.empty()) MESSAGE("no SIMD kernel set in this build (PNEUMA_NO_SIMD): scalar only");
    double worst[5] = {0, 0, 0, 0, 0};  // sparse, dense onto rest, normals, batch, batch dense (ratio to the bound)
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
        for (uint32_t affected : {0u, 1u, 3u, 15u, 16u, 17u, 31u, 32u, 33u, 63u, 64u, 65u, 129u, 1000u}) {
            Asset a;
            REQUIRE(make_random_asset(a, 1200, affected, 7, storage, affected * 31 + storage, true, /*random_rest=*/true));
            const uint32_t M = 7, N = 1200, A = affected;
            CHECK(pn_baked_affected_count(&a.baked) == A);
            const std::vector<double> mag = magnitudes(a, false), nmag = magnitudes(a, true);
            for (float s : {-0.5f, 0.f, 0.33f, 1.f, 2.f})
                for (float v : {-5.f, -1.f, 0.7f, 3.f, 9.f}) {
                    std::vector<float> w(M);
                    REQUIRE(pn_weights(&a.baked, s, v, w.data(), M) == PN_OK);
                    for (uint32_t k : {M, 3u, 0u}) {
                        const double wm = weighted_magnitude(mag, w.data(), k), wn = weighted_magnitude(nmag, w.data(), k);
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
                            const double r[3] = {worst_ratio(sp, 1, ref_sparse.data(), A, wm, nullptr),
                                                 worst_ratio(de, 1, ref_dense.data(), N, wm, a.rest.data()),
                                                 worst_ratio(nn, 0, ref_n.data(), N, wn, nullptr)};
                            CHECK(r[0] <= 1.0);
                            CHECK(r[1] <= 1.0);
                            CHECK(r[2] <= 1.0);
                            for (int i = 0; i < 3; ++i) worst[i] = std::max(worst[i], r[i]);
                        }
                    }
                }
            // batch: group sizes 1..37 on every kernel set vs scalar single calls, sparse and
            // dense onto rest (rows of the weights 9 floats apart: weight_stride > k)
            for (uint32_t npc : {1u, 2u, 4u, 5u, 9u, 37u}) {  // 37: chunks of 16 NPCs + a partial group
                constexpr uint32_t kWs = 9;
                std::vector<float> ws(size_t(npc) * kWs, 1e9f);
                for (uint32_t n = 0; n < npc; ++n) REQUIRE(pn_weights(&a.baked, n * 0.13f, n * 0.4f - 1.f, &ws[n * kWs], M) == PN_OK);
                REQUIRE(pn_set_isa(PN_ISA_SCALAR) == PN_OK);
                std::vector<float> ref(size_t(npc) * A * 3), ref_dense(size_t(npc) * N * 3);
                for (uint32_t n = 0; n < npc; ++n) {
                    REQUIRE(pn_evaluate_sparse(&a.baked, &ws[n * kWs], M, 0, ref.data() + size_t(n) * A * 3, 12, A) == PN_OK);
                    pn_eval_job j{&a.baked, &ws[n * kWs], M, 0, a.rest.data(), 12, ref_dense.data() + size_t(n) * N * 3, 12, N};
                    REQUIRE(pn_evaluate(&j) == PN_OK);
                }
                for (pn_isa isa : isas) {
                    const std::string isa_name = pn_isa_name(isa);
                    CAPTURE(isa_name);
                    CAPTURE(affected);
                    CAPTURE(npc);
                    REQUIRE(pn_set_isa(isa) == PN_OK);
                    std::vector<float> out(size_t(npc) * A * 3 + 1), dense(size_t(npc) * N * 3 + 1);
                    REQUIRE(pn_evaluate_batch(&a.baked, ws.data(), kWs, M, npc, out.data() + 1, 12, size_t(A) * 12) == PN_OK);
                    REQUIRE(pn_evaluate_batch_dense(&a.baked, ws.data(), kWs, M, npc, a.rest.data(), 12, dense.data() + 1, 12,
                                                    size_t(N) * 12) == PN_OK);
                    for (uint32_t n = 0; n < npc; ++n) {
                        const double wm = weighted_magnitude(mag, &ws[n * kWs], M);
                        const double rb = worst_ratio(out, 1 + size_t(n) * A * 3, ref.data() + size_t(n) * A * 3, A, wm, nullptr);
                        const double rd = worst_ratio(dense, 1 + size_t(n) * N * 3, ref_dense.data() + size_t(n) * N * 3, N, wm, a.rest.data());
                        CHECK(rb <= 1.0);
                        CHECK(rd <= 1.0);
                        worst[3] = std::max(worst[3], rb);
                        worst[4] = std::max(worst[4], rd);
                    }
                }
            }
        }
    MESSAGE("worst |SIMD - scalar| / stated bound: sparse " << worst[0] << ", dense onto rest " << worst[1] << ", normals " << worst[2]
                                                            << ", batch " << worst[3] << ", batch dense " << worst[4]);
}

// Every kernel set, the scalar one included, writes strided and interleaved outputs (12, 16, 32
// and 44 bytes, the header's range: >= 12, a multiple of 4) equal to its own packed result's
// reference, the scalar packed result, within the bound; reads rest positions at their own stride
// (the bytes between rest positions hold 1e6 m, so a read at the wrong stride shows); and
// writes no byte between or around its outputs.
TEST_CASE("strided and interleaved outputs and rest positions: every kernel set, every entry point, nothing written between outputs") {
    IsaGuard guard;
    std::vector<pn_isa> isas = simd_isas();
    isas.insert(isas.begin(), PN_ISA_SCALAR);
    struct Layout {
        size_t out, rest;
    };
    const Layout layouts[] = {{12, 12}, {16, 16}, {32, 12}, {12, 32}, {44, 44}, {16, 44}, {32, 24}};
    int evaluations = 0;
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
        for (uint32_t affected : {1u, 17u, 65u, 700u}) {
            Asset a;
            REQUIRE(make_random_asset(a, 800, affected, 7, storage, affected * 13 + storage, true, /*random_rest=*/true));
            const uint32_t M = 7, N = 800, A = affected, npc = 5;
            const std::vector<double> mag = magnitudes(a, false), nmag = magnitudes(a, true);
            std::vector<float> ws(size_t(npc) * M);
            for (uint32_t n = 0; n < npc; ++n) REQUIRE(pn_weights(&a.baked, 0.2f * n, 2.5f - n, &ws[n * M], M) == PN_OK);
            for (uint32_t k : {M, 3u}) {
                const float* w = ws.data();  // NPC 0's weights for the single evaluations
                const double wm = weighted_magnitude(mag, w, k), wn = weighted_magnitude(nmag, w, k);
                REQUIRE(pn_set_isa(PN_ISA_SCALAR) == PN_OK);
                std::vector<float> ref_sparse(size_t(A) * 3), ref_n(size_t(A) * 3), ref_delta(size_t(N) * 3), ref_rest(size_t(N) * 3);
                std::vector<float> ref_batch(size_t(npc) * A * 3), ref_bdense(size_t(npc) * N * 3);
                REQUIRE(pn_evaluate_sparse(&a.baked, w, k, 0, ref_sparse.data(), 12, A) == PN_OK);
                REQUIRE(pn_evaluate_sparse(&a.baked, w, k, PN_EVAL_NORMALS, ref_n.data(), 12, A) == PN_OK);
                pn_eval_job jd{&a.baked, w, k, 0, nullptr, 0, ref_delta.data(), 12, N};
                REQUIRE(pn_evaluate(&jd) == PN_OK);
                pn_eval_job jr{&a.baked, w, k, 0, a.rest.data(), 12, ref_rest.data(), 12, N};
                REQUIRE(pn_evaluate(&jr) == PN_OK);
                for (uint32_t n = 0; n < npc; ++n) {
                    REQUIRE(pn_evaluate_sparse(&a.baked, &ws[n * M], k, 0, &ref_batch[size_t(n) * A * 3], 12, A) == PN_OK);
                    pn_eval_job j{&a.baked, &ws[n * M], k, 0, a.rest.data(), 12, &ref_bdense[size_t(n) * N * 3], 12, N};
                    REQUIRE(pn_evaluate(&j) == PN_OK);
                }
                for (const Layout& l : layouts) {
                    // rest positions at their own stride, 8 bytes into a buffer whose other floats are 1e6
                    Strided rest(N, l.rest, 8);
                    for (size_t x = 0; x < rest.bytes.size() / 4; ++x) {
                        const float big = 1e6f;
                        std::memcpy(&rest.bytes[x * 4], &big, 4);
                    }
                    for (uint32_t i = 0; i < N; ++i)
                        for (int c = 0; c < 3; ++c) rest.set(0, i, c, a.rest[size_t(i) * 3 + c]);
                    for (pn_isa isa : isas) {
                        const std::string isa_name = pn_isa_name(isa);
                        CAPTURE(isa_name);
                        CAPTURE(storage);
                        CAPTURE(affected);
                        CAPTURE(k);
                        CAPTURE(l.out);
                        CAPTURE(l.rest);
                        REQUIRE(pn_set_isa(isa) == PN_OK);
                        Strided sp(A, l.out), nn(A, l.out), delta(N, l.out), onto(N, l.out);
                        // NPCs 16 bytes further apart than their outputs need
                        Strided batch(A, l.out, 4, npc, A * l.out + 16), bdense(N, l.out, 4, npc, N * l.out + 16);
                        REQUIRE(pn_evaluate_sparse(&a.baked, w, k, 0, sp.data(), l.out, A) == PN_OK);
                        REQUIRE(pn_evaluate_sparse(&a.baked, w, k, PN_EVAL_NORMALS, nn.data(), l.out, A) == PN_OK);
                        pn_eval_job j1{&a.baked, w, k, 0, nullptr, 0, delta.data(), l.out, N};
                        REQUIRE(pn_evaluate(&j1) == PN_OK);
                        pn_eval_job j2{&a.baked, w, k, 0, rest.data(), l.rest, onto.data(), l.out, N};
                        REQUIRE(pn_evaluate(&j2) == PN_OK);
                        REQUIRE(pn_evaluate_batch(&a.baked, ws.data(), M, k, npc, batch.data(), l.out, batch.group_stride) == PN_OK);
                        REQUIRE(pn_evaluate_batch_dense(&a.baked, ws.data(), M, k, npc, rest.data(), l.rest, bdense.data(), l.out,
                                                        bdense.group_stride) == PN_OK);
                        CHECK(worst_ratio(sp, 0, ref_sparse.data(), wm, nullptr) <= 1.0);
                        CHECK(worst_ratio(nn, 0, ref_n.data(), wn, nullptr) <= 1.0);
                        CHECK(worst_ratio(delta, 0, ref_delta.data(), wm, nullptr) <= 1.0);
                        CHECK(worst_ratio(onto, 0, ref_rest.data(), wm, a.rest.data()) <= 1.0);
                        for (uint32_t n = 0; n < npc; ++n) {
                            CAPTURE(n);
                            const double wb = weighted_magnitude(mag, &ws[n * M], k);
                            CHECK(worst_ratio(batch, n, &ref_batch[size_t(n) * A * 3], wb, nullptr) <= 1.0);
                            CHECK(worst_ratio(bdense, n, &ref_bdense[size_t(n) * N * 3], wb, a.rest.data()) <= 1.0);
                        }
                        for (const Strided* s : {&sp, &nn, &delta, &onto, &batch, &bdense}) CHECK(s->touched_outside() == 0);
                        evaluations += 6;
                    }
                }
            }
        }
    MESSAGE(evaluations << " strided evaluations compared on " << isas.size() << " kernel sets");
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
