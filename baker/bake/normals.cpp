// Normal delta bases: the change of the area-weighted vertex normals that each position basis
// causes at unit weight (a finite difference on the character's own triangles).
#include "../character_internal.hpp"
#include "context.hpp"

namespace pneuma::baker::bake {

Status normal_bases(Context& cx) {
    RawBaked& raw = cx.out.raw;
    raw.bases = cx.deltas;
    if (!cx.o.normals) return {};
    const Character& ch = cx.ch;
    const uint32_t N = cx.N;
    raw.normal_bases.assign(cx.M, std::vector<float>(size_t(N) * 3, 0.f));
    std::vector<float> n0(size_t(N) * 3), n1(size_t(N) * 3), p(size_t(N) * 3);
    detail::compute_normals(ch.positions, ch.indices, 0, N, n0);
    for (uint32_t m = 0; m < cx.M; ++m) {
        for (size_t i = 0; i < p.size(); ++i) p[i] = ch.positions[i] + cx.deltas[m][i];
        detail::compute_normals(p, ch.indices, 0, N, n1);
        for (size_t i = 0; i < p.size(); ++i) raw.normal_bases[m][i] = n1[i] - n0[i];
    }
    // Vertices the bases do not move keep zero normal deltas exactly (sparsity).
    for (uint32_t v = 0; v < N; ++v) {
        bool moves = false;
        for (uint32_t m = 0; m < cx.M && !moves; ++m)
            for (int k = 0; k < 3; ++k) moves |= cx.deltas[m][size_t(v) * 3 + k] != 0.f;
        if (!moves)
            for (uint32_t m = 0; m < cx.M; ++m)
                for (int k = 0; k < 3; ++k) raw.normal_bases[m][size_t(v) * 3 + k] = 0.f;
    }
    return {};
}

}  // namespace pneuma::baker::bake
