// Morph targets and weights animations from a baked asset (gltf_export.hpp).
#include <cmath>
#include <string>
#include <vector>

#include "pneuma/baker/gltf_export.hpp"

namespace pneuma::baker {

namespace {

// Scatters affected_count packed float3 into a dense vertex_count float3 array.
void scatter(const std::vector<uint32_t>& affected, const std::vector<float>& packed, std::vector<float>& dense) {
    for (size_t i = 0; i < affected.size(); ++i)
        for (int k = 0; k < 3; ++k) dense[size_t(affected[i]) * 3 + k] = packed[i * 3 + k];
}

uint32_t used_bases(const pn_baked& baked, const MorphTargetOptions& o) {
    const uint32_t M = pn_baked_basis_count(&baked);
    return o.k < M ? o.k : M;
}

}  // namespace

Status morph_targets_from_baked(const pn_baked& baked, uint32_t vertex_count, const MorphTargetOptions& o,
                                MorphTargets& out) {
    out = {};
    if (pn_baked_vertex_count(&baked) != vertex_count)
        return Status::error("morph targets: the asset has " + std::to_string(pn_baked_vertex_count(&baked)) +
                             " vertices, the character " + std::to_string(vertex_count));
    const uint32_t M = pn_baked_basis_count(&baked), A = pn_baked_affected_count(&baked);
    std::vector<uint32_t> affected(A);
    pn_baked_affected_indices(&baked, affected.data(), A);
    std::vector<float> packed(size_t(A) * 3 + 3);
    const bool normals = o.normals && baked.normals != nullptr;
    const uint32_t k = used_bases(baked, o);
    if (!(o.s >= 0.f && o.s <= 1.f)) return Status::error("morph targets: s must be in [0, 1]");

    if (o.mode == MorphMode::Bases) {
        std::vector<float> w(M + 1, 0.f);
        for (uint32_t m = 0; m < k; ++m) {
            std::fill(w.begin(), w.end(), 0.f);
            w[m] = 1.f;
            out.names.push_back("breath_basis_" + std::to_string(m));
            std::vector<float> dense(size_t(vertex_count) * 3, 0.f);
            if (pn_result r = pn_evaluate_sparse(&baked, w.data(), m + 1, PN_EVAL_DEFAULT, packed.data(), 12, A + 1); r != PN_OK)
                return Status::error(std::string("morph targets: pn_evaluate_sparse: ") + pn_result_message(r));
            scatter(affected, packed, dense);
            out.positions.push_back(std::move(dense));
            if (normals) {
                std::vector<float> nd(size_t(vertex_count) * 3, 0.f);
                if (pn_result r = pn_evaluate_sparse(&baked, w.data(), m + 1, PN_EVAL_NORMALS, packed.data(), 12, A + 1); r != PN_OK)
                    return Status::error(std::string("morph targets: pn_evaluate_sparse: ") + pn_result_message(r));
                scatter(affected, packed, nd);
                out.normals.push_back(std::move(nd));
            }
        }
        std::vector<float> w0(M + 1, 0.f);
        pn_weights(&baked, o.s, 0.f, w0.data(), M + 1);
        out.default_weights.assign(w0.begin(), w0.begin() + k);
    } else {
        // Linear-in-v tables collapse exactly; bicubic ones to their least-squares line over v
        // (pn_collapse; the bake report gives its error).
        if (baked.table == nullptr) return Status::error("morph targets: the asset has no weight table");
        std::vector<float> a(size_t(A) * 3 + 3), b(size_t(A) * 3 + 3);
        if (pn_result r = pn_collapse(&baked, o.s, k, a.data(), b.data(), A + 1); r != PN_OK)
            return Status::error(std::string("morph targets: pn_collapse: ") + pn_result_message(r));
        std::vector<float> da(size_t(vertex_count) * 3, 0.f), db(size_t(vertex_count) * 3, 0.f);
        scatter(affected, a, da);
        scatter(affected, b, db);
        out.names = {"breath_offset", "breath_per_litre"};
        out.positions.push_back(std::move(da));
        out.positions.push_back(std::move(db));
        out.default_weights = {1.f, 0.f};
    }
    return {};
}

Status breathing_animation(const pn_baked& baked, const MorphTargetOptions& o, std::span<const BreathSample> series,
                           MorphAnimation& out) {
    out.times.clear();
    out.weights.clear();
    if (series.empty()) return Status::error("breathing animation: the clip has no samples");
    const uint32_t M = pn_baked_basis_count(&baked), k = used_bases(baked, o);
    std::vector<float> w(M + 1);
    for (size_t i = 0; i < series.size(); ++i) {
        const BreathSample& b = series[i];
        if (!std::isfinite(b.time_s) || !std::isfinite(b.s) || !std::isfinite(b.v))
            return Status::error("breathing animation: sample " + std::to_string(i) + " is not finite");
        if (i > 0 && !(b.time_s > series[i - 1].time_s))
            return Status::error("breathing animation: sample " + std::to_string(i) + ": times must increase strictly");
        out.times.push_back(b.time_s);
        if (o.mode == MorphMode::Bases) {
            pn_weights(&baked, b.s, b.v, w.data(), M + 1);
            out.weights.insert(out.weights.end(), w.begin(), w.begin() + k);
        } else {
            float vmin, vmax, smin, smax;
            pn_baked_ranges(&baked, &smin, &smax, &vmin, &vmax);
            out.weights.push_back(1.f);
            out.weights.push_back(std::fmin(std::fmax(b.v, vmin), vmax));
        }
    }
    return {};
}

}  // namespace pneuma::baker
