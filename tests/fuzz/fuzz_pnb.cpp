// libFuzzer harness: the .pnb loader, and every per-frame call on whatever it accepts.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "pneuma/pneuma.h"

#include "container_input.hpp"

namespace {

void exercise(void* bytes, size_t size) {
    pn_baked b;
    if (pn_baked_load(bytes, size, &b) == PN_OK) {
        const uint32_t M = pn_baked_basis_count(&b), N = pn_baked_vertex_count(&b), A = pn_baked_affected_count(&b),
                       J = pn_baked_joint_count(&b);
        if (N <= (1u << 20)) {  // keep each run fast; the loader's limits are tested elsewhere
            std::vector<float> w(M), out(size_t(N) * 3 + 3), sparse(size_t(A) * 3 + 3), q(size_t(J) * 4 + 4);
            pn_weights(&b, 0.5f, 1.f, w.data(), M);
            pn_eval_job job{&b, w.data(), M, 0, nullptr, 0, out.data(), 12, N};
            pn_evaluate(&job);
            pn_evaluate_sparse(&b, w.data(), M, 0, sparse.data(), 12, A);
            pn_pose(&b, 0.5f, 1.f, 0.5f, 1.f, q.data(), J);
            std::vector<float> ca(size_t(A) * 3 + 3), cb(size_t(A) * 3 + 3);
            pn_collapse(&b, 0.5f, M, ca.data(), cb.data(), A);
            uint64_t meta = 0;
            pn_baked_metadata(&b, &meta);
            for (uint32_t j = 0; j < J; ++j) pn_baked_find_joint(&b, pn_baked_joint_name(&b, j));
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return fuzz_container_input(data, size, [](void* bytes, size_t n) { exercise(bytes, n); });
}
