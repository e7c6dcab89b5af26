// The report's figures, from the written asset as the runtime evaluates it (pn_weights,
// pn_evaluate), measured on the character: volume change and chest share over a grid of (s, v)
// that includes points between the table's knots, the motion of the head, hands and feet, the
// legs, the parts outside the torso, where chest and stomach breathing peak, smoothness and the
// collapse error. Where the fitted template stood in for the calibration, the same volume and
// share figures are also given for it, labelled as the proxy's.
#include <algorithm>
#include <cmath>

#include "context.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker::bake {

namespace {

constexpr float kS[] = {0.f, 0.1f, 0.25f, 0.35f, 0.5f, 0.6f, 0.75f, 0.85f, 1.f};
constexpr float kV[] = {-1.f, -0.7f, -0.5f, 0.4f, 0.5f, 1.f, 1.3f, 2.f, 2.6f, 3.f};

struct Asset {
    AlignedBytes img;
    pn_baked b{};
    uint32_t M = 0, N = 0;
    std::vector<float> delta(float s, float v) const {
        std::vector<float> w(M + 1), d(size_t(N) * 3, 0.f);
        pn_weights(&b, s, v, w.data(), M + 1);
        pn_eval_job job{};
        job.baked = &b, job.weights = w.data(), job.k = M, job.out = d.data(), job.out_stride = 12, job.out_count = N;
        pn_evaluate(&job);
        return d;
    }
    // The asset's weights as weights of the model's components (BakeResult::basis_from_model).
    std::vector<double> model_order_weights(float s, float v, const std::vector<std::vector<double>>& basis_from_model) const {
        std::vector<float> w(M + 1);
        pn_weights(&b, s, v, w.data(), M + 1);
        std::vector<double> wd(basis_from_model.empty() ? 0 : basis_from_model[0].size(), 0.0);
        for (uint32_t i = 0; i < M; ++i)
            for (size_t m = 0; m < wd.size(); ++m) wd[m] += w[i] * basis_from_model[i][m];
        return wd;
    }
};

struct Errors {
    double volume = 0, share = 0;
    void add(const Measure& r, float s, float v) {
        volume = std::max(volume, std::fabs(r.dv - v) / std::max(std::fabs((double)v), 0.5));
        if (std::fabs(v) >= 0.5f && std::fabs(r.torso) > 1e-9) share = std::max(share, std::fabs(r.share - s));
    }
};

double len(const std::vector<float>& d, size_t i) {
    return std::sqrt((double)d[i * 3] * d[i * 3] + (double)d[i * 3 + 1] * d[i * 3 + 1] + (double)d[i * 3 + 2] * d[i * 3 + 2]);
}

// Locality at maximum inhale: the legs below the crotch (leg class lower than the lowest torso
// vertex, above 10% of the height; p95, chest breathing), the largest motion of the other classes
// farther than 3% of the height from the torso (the band where arms and thighs meet the torso
// moves with it) relative to the torso's, and where the motion sits: its |delta|-weighted height
// within the chest and stomach regions (0 their bottom, 1 their top), chest (s_max) and stomach
// (s_min) breathing.
void locality(Context& cx, const Asset& a, float smin, float smax, float vtop) {
    BakeReport& rep = cx.out.report;
    const std::vector<uint8_t>& cls = cx.out.vertex_class;
    double ylo = INFINITY, yhi = -INFINITY, crotch = INFINITY;
    for (uint32_t i = 0; i < cx.N; ++i) {
        const double y = cx.ch.positions[i * 3 + 1];
        ylo = std::min(ylo, y), yhi = std::max(yhi, y);
        if ((BodyClass)cls[i] == BodyClass::Torso) crotch = std::min(crotch, y);
    }
    const double H = std::max(1e-9, yhi - ylo);
    const std::vector<double> dist = distance_to_torso(cx.ch.positions, cls, 0.03 * H);
    // The labelled torso's span on the character (the measurement surface's chest and stomach).
    double tlo = INFINITY, thi = -INFINITY;
    const MeasureSurface& s = cx.character_surface.tri.empty() ? cx.surface : cx.character_surface;
    for (size_t t = 0; t < s.region.size(); ++t)
        if (s.region[t] != kRegionNone)
            for (int k = 0; k < 3; ++k) tlo = std::min(tlo, (double)s.x[size_t(s.tri[t * 3 + k]) * 3 + 1]), thi = std::max(thi, (double)s.x[size_t(s.tri[t * 3 + k]) * 3 + 1]);
    rep.outside_torso_ratio = 0;
    for (int type = 0; type < 2; ++type) {
        const std::vector<float> d = a.delta(type ? smin : smax, vtop);
        double torso = 0, outside = 0, wsum = 0, hsum = 0;
        std::vector<double> legs;
        for (uint32_t i = 0; i < cx.N; ++i) {
            const double l = len(d, i) * 1e3, y = cx.ch.positions[i * 3 + 1];
            wsum += l, hsum += l * y;
            if ((BodyClass)cls[i] == BodyClass::Torso) torso = std::max(torso, l);
            else if (dist[i] >= 0.03 * H) outside = std::max(outside, l);
            if ((BodyClass)cls[i] == BodyClass::Leg && y < crotch && y > ylo + 0.1 * H) legs.push_back(l);
        }
        const double c = wsum > 0 ? hsum / wsum : 0;
        (type ? rep.stomach_centroid_height : rep.chest_centroid_height) = thi > tlo ? (c - tlo) / (thi - tlo) : 0;
        if (type == 0) {
            std::sort(legs.begin(), legs.end());
            rep.legs_p95_mm = legs.empty() ? 0 : legs[std::min(legs.size() - 1, (size_t)std::floor(0.95 * (legs.size() - 1) + 0.5))];
            rep.torso_max_mm = torso;
        }
        rep.outside_torso_ratio = std::max(rep.outside_torso_ratio, torso > 0 ? outside / torso : 0.0);
    }
}

// Largest |delta - mean of the welded neighbours| (mm): steps and spikes in the field.
double roughness_mm(const std::vector<float>& d, const std::vector<std::vector<uint32_t>>& nb, const std::vector<uint32_t>& weld) {
    double worst = 0;
    for (size_t i = 0; i < weld.size(); ++i) {
        if (weld[i] != i || nb[i].empty()) continue;
        double mean[3] = {0, 0, 0};
        for (uint32_t j : nb[i])
            for (int k = 0; k < 3; ++k) mean[k] += d[size_t(j) * 3 + k];
        double e = 0;
        for (int k = 0; k < 3; ++k) {
            const double q = d[i * 3 + k] - mean[k] / nb[i].size();
            e += q * q;
        }
        worst = std::max(worst, std::sqrt(e) * 1e3);
    }
    return worst;
}

}  // namespace

Status measure_fidelity(Context& cx) {
    BakeReport& rep = cx.out.report;
    Asset a;
    a.img = AlignedBytes(cx.out.pnb.data(), cx.out.pnb.size());
    if (pn_result r = pn_baked_load(a.img.data(), a.img.size(), &a.b); r != PN_OK)
        return Status::error(cx.at + "the written asset does not load: " + pn_result_message(r));
    a.M = pn_baked_basis_count(&a.b), a.N = pn_baked_vertex_count(&a.b);
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&a.b, &smin, &smax, &vmin, &vmax);
    const bool on_character = cx.surface.kind == "character";
    const MeasureSurface* character = on_character ? &cx.surface : (cx.character_surface.tri.empty() ? nullptr : &cx.character_surface);
    Errors ch_err, proxy_err;
    std::vector<float> tmp;
    std::vector<uint32_t> weld;
    const auto nb = welded_neighbours(cx.ch.positions, cx.ch.indices, weld);
    for (float s : kS)
        for (float v : kV) {
            if (v < vmin || v > vmax) continue;
            const std::vector<float> d = a.delta(s, v);
            if (character) {
                std::vector<float> x = cx.ch.positions;
                for (size_t i = 0; i < x.size(); ++i) x[i] += d[i];
                ch_err.add(measure_positions(*character, x), s, v);
            }
            if (!on_character) proxy_err.add(measure_weights(cx.surface, a.model_order_weights(s, v, cx.out.basis_from_model), tmp), s, v);
            for (uint32_t i = 0; i < cx.N; ++i) {
                const BodyClass c = (BodyClass)cx.out.vertex_class[i];
                const double l = len(d, i) * 1e3;
                if (c == BodyClass::Hand || c == BodyClass::Foot || c == BodyClass::Head) rep.max_extremity_motion_mm = std::max(rep.max_extremity_motion_mm, l);
                if (v == vmax || v == 3.f) rep.max_displacement_mm = std::max(rep.max_displacement_mm, l);
            }
            if (v == vmax || v == 3.f) rep.max_roughness_mm = std::max(rep.max_roughness_mm, roughness_mm(d, nb, weld));
        }
    rep.max_volume_error = ch_err.volume, rep.max_chest_share_error = ch_err.share;
    rep.character_rest_volume_l = character ? character->v0 : 0;
    rep.torso_rest_volume_l = character ? character->rest.torso_l() : 0;
    if (!on_character) rep.proxy_volume_error = proxy_err.volume, rep.proxy_chest_share_error = proxy_err.share;
    locality(cx, a, smin, smax, std::min(3.f, vmax));
    for (float s : {0.f, 0.25f, 0.5f, 0.75f, 1.f}) rep.collapse_error_mm = std::max(rep.collapse_error_mm, baked_collapse_error_mm(a.b, s));
    cx.out.measure_vertices = cx.surface.x;
    cx.out.measure_triangles = cx.surface.tri;
    cx.out.measure_region = cx.surface.region;
    cx.out.measure_source_triangle = cx.surface.source_triangle;
    cx.out.measure_deltas = cx.surface.d;
    return {};
}

}  // namespace pneuma::baker::bake
