// A breath clip resampled into morph-target weight keyframes for a baked character: the
// sampler input (times) and output (weights) of a glTF animation "weights" channel.
#include <algorithm>
#include <cmath>

#include "pneuma/baker/clip.hpp"

namespace pneuma::baker {

Status clip_morph_weights(const pn_clip& clip, const pn_baked& baked, const MorphWeightsOptions& o,
                          MorphWeightsAnimation& out) {
    out = MorphWeightsAnimation{};
    if (!clip.info || !baked.info) return Status::error("clip animation: clip or baked asset not loaded");
    if (!(o.fps > 0 && o.fps <= 1000)) return Status::error("clip animation: fps must be in (0, 1000]");
    const uint32_t M = pn_baked_basis_count(&baked);
    const uint32_t k = o.k == 0 ? M : o.k;
    if (k > M) return Status::error("clip animation: k = " + std::to_string(k) + " exceeds the asset's " + std::to_string(M) + " bases");
    if (o.collapsed && o.share < 0.f)
        return Status::error("clip animation: collapsed (A/B) targets need a fixed chest share (--share)");
    if (o.share > 1.f || !std::isfinite(o.volume_scale)) return Status::error("clip animation: share must be <= 1 and the volume scale finite");

    const double d = clip.info->duration_s;
    const size_t frames = (size_t)std::ceil(d * o.fps - 1e-9) + 1;
    out.times.resize(frames);
    for (size_t f = 0; f < frames; ++f) out.times[f] = (float)std::min(d, (double)f / o.fps);

    if (o.collapsed) {
        const uint32_t n = pn_baked_affected_count(&baked);
        out.target_a.resize((size_t)n * 3);
        out.target_b.resize((size_t)n * 3);
        out.affected.resize(n);
        pn_baked_affected_indices(&baked, out.affected.data(), n);
        if (const pn_result r = pn_collapse(&baked, o.share, k, out.target_a.data(), out.target_b.data(), n); r != PN_OK)
            return Status::error(std::string("clip animation: collapse failed: ") + pn_result_message(r));
        out.target_count = 2;
    } else {
        out.target_count = k;
    }
    out.weights.resize(frames * out.target_count);
    std::vector<float> w(M);
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    for (size_t f = 0; f < frames; ++f) {
        float v, s;
        pn_clip_sample(&clip, out.times[f], 0, &cur, &v, &s);
        v = (v - clip.info->rest_level_l) * o.volume_scale;
        if (o.share >= 0.f) s = o.share;
        float* row = out.weights.data() + f * out.target_count;
        if (o.collapsed) {
            float lo, hi, vmin, vmax;
            pn_baked_ranges(&baked, &lo, &hi, &vmin, &vmax);
            row[0] = 1.f;
            row[1] = std::clamp(v, vmin, vmax);  // pn_weights clamps v the same way
        } else {
            if (const pn_result r = pn_weights(&baked, s, v, w.data(), M); r != PN_OK)
                return Status::error(std::string("clip animation: weights failed: ") + pn_result_message(r));
            std::copy(w.begin(), w.begin() + k, row);
        }
    }
    return {};
}

}  // namespace pneuma::baker
