// The per-frame API allocates nothing, and one loaded asset serves many threads at once.
#include <doctest/doctest.h>

#include <thread>

#include "alloc_counter.hpp"
#include "support.hpp"

using namespace pneuma_test;

TEST_CASE("per-frame calls allocate nothing") {
    Asset a;
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = 3000;
    o.normals = true;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked),
                   A = pn_baked_affected_count(&a.baked), J = pn_baked_joint_count(&a.baked);
    std::vector<float> w(M), out(size_t(N) * 3), sparse(size_t(A) * 3), ca(size_t(A) * 3), cb(size_t(A) * 3),
        q(size_t(J) * 4), ws(size_t(64) * M), batch(size_t(64) * A * 3), batch_dense(size_t(8) * N * 3);
    for (uint32_t n = 0; n < 64; ++n) pn_weights(&a.baked, n / 63.f, 1.f, &ws[n * M], M);
    for (pn_isa isa : {PN_ISA_SCALAR, PN_ISA_SSE2, PN_ISA_AVX2, PN_ISA_AVX512, PN_ISA_NEON, PN_ISA_WASM_SIMD128}) {
        if (pn_set_isa(isa) != PN_OK) continue;  // not in this build or not on this CPU
        const std::string isa_name = pn_isa_name(isa);
        CAPTURE(isa_name);
        AllocationScope scope;
        for (int frame = 0; frame < 10; ++frame) {
            pn_weights(&a.baked, 0.4f, 0.1f * frame, w.data(), M);
            pn_eval_job job{&a.baked, w.data(), M, 0, a.rest.data(), 12, out.data(), 12, N};
            pn_evaluate(&job);
            job.flags = PN_EVAL_NORMALS;
            pn_evaluate(&job);
            pn_evaluate_sparse(&a.baked, w.data(), M / 2, 0, sparse.data(), 12, A);
            pn_pose(&a.baked, 0.4f, 0.1f * frame, 0.5f, 1.f, q.data(), J);
            pn_collapse(&a.baked, 0.4f, M, ca.data(), cb.data(), A);
            pn_evaluate_collapsed(ca.data(), cb.data(), 0.3f, sparse.data(), sparse.size());
            pn_evaluate_batch(&a.baked, ws.data(), M, M, 64, batch.data(), 12, size_t(A) * 12);
            pn_evaluate_batch_dense(&a.baked, ws.data(), M, M, 8, nullptr, 0, batch_dense.data(), 12, size_t(N) * 12);
            pn_baked ignored;
            pn_baked_load(a.bytes.data(), a.bytes.size(), &ignored);  // loading is in place too
        }
        CHECK(scope.stop() == 0);
    }
    pn_set_isa(PN_ISA_AUTO);
    {  // the collapse of a bicubic table (least-squares fit over v) allocates nothing either
        Asset bc;
        pneuma::baker::SyntheticAssetOptions ob;
        ob.vertex_count = 1000;
        ob.v_knots = 7;
        REQUIRE(build(bc, ob));
        REQUIRE(bc.baked.table->kind == PN_TABLE_BICUBIC);
        const uint32_t Mb = pn_baked_basis_count(&bc.baked), Ab = pn_baked_affected_count(&bc.baked);
        std::vector<float> ba(size_t(Ab) * 3), bb(ba.size());
        int failures = 0;
        AllocationScope scope;
        for (int frame = 0; frame < 10; ++frame) failures += pn_collapse(&bc.baked, 0.1f * frame, Mb, ba.data(), bb.data(), Ab) != PN_OK;
        CHECK(scope.stop() == 0);
        CHECK(failures == 0);
    }
    // the hook itself works (guards against a silently dead counter)
    AllocationScope probe;
    // Direct calls: a new-expression may be elided by the optimizer (clang does), these may not.
    void* p = ::operator new(64);
    ::operator delete(p);
    CHECK(probe.stop() >= 2);
    MESSAGE("malloc-family hooks active: " << std::string(malloc_hooks_active() ? "yes" : "no (sanitizer build: operator new only)"));
}

TEST_CASE("one asset, many threads, identical results") {
    Asset a;
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = 4000;
    REQUIRE(build(a, o));
    const uint32_t M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked);
    std::vector<float> w(M);
    pn_weights(&a.baked, 0.6f, 1.5f, w.data(), M);
    std::vector<float> expected(size_t(N) * 3);
    pn_eval_job job{&a.baked, w.data(), M, 0, a.rest.data(), 12, expected.data(), 12, N};
    REQUIRE(pn_evaluate(&job) == PN_OK);
    constexpr int kThreads = 4;
    std::vector<std::vector<float>> results(kThreads, std::vector<float>(size_t(N) * 3));
    std::vector<int> ok(kThreads, 1);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
        threads.emplace_back([&, t] {
            std::vector<float> wt(M);
            for (int i = 0; i < 50; ++i) {
                pn_weights(&a.baked, 0.6f, 1.5f, wt.data(), M);
                pn_eval_job j{&a.baked, wt.data(), M, 0, a.rest.data(), 12, results[t].data(), 12, N};
                if (pn_evaluate(&j) != PN_OK) ok[t] = 0;
                if (results[t] != expected) ok[t] = 0;
            }
        });
    for (auto& th : threads) th.join();
    for (int t = 0; t < kThreads; ++t) CHECK(ok[t] == 1);
}
