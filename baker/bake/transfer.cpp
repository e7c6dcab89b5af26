// The fitted template's fields onto the character (transfer path): every character vertex takes
// the fields at its closest point on the fitted template among the triangles of its own body
// class (barycentric interpolation); vertices of other parts than the body (clothes,
// accessories: surface.cpp, find_body) are weighted 1 within transfer_full_m of the fitted
// template and fading to 0 at transfer_zero_m, so they follow the body beneath them. Then the
// fields are smoothed over the character's welded surface.
#include <algorithm>
#include <cmath>

#include "closest_point.hpp"
#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

constexpr int kClasses = 6;

void closest_point_transfer(Context& cx) {
    const std::vector<uint32_t>& T = cx.model.triangles;
    std::vector<std::vector<uint32_t>> by_class(kClasses);
    for (size_t t = 0; t < cx.TT; ++t) by_class[cx.tpl_tclass[t]].push_back((uint32_t)t);
    std::vector<detail::TriangleGrid> grids(kClasses);
    for (int c = 0; c < kClasses; ++c)
        if (!by_class[c].empty()) grids[c].build(&cx.fitted, &T, by_class[c]);
    detail::TriangleGrid all;
    all.build(&cx.fitted, &T, {});
    const float f0 = cx.o.transfer_full_m, f1 = std::max(cx.o.transfer_zero_m, cx.o.transfer_full_m + 1e-6f);
    cx.deltas.assign(cx.M, std::vector<float>(size_t(cx.N) * 3, 0.f));
    for (uint32_t v = 0; v < cx.N; ++v) {
        const uint8_t c = cx.out.vertex_class[v];
        const detail::TriangleGrid& g = grids[c].empty() ? all : grids[c];
        const detail::ClosestHit h = g.closest(&cx.ch.positions[size_t(v) * 3]);
        if (h.triangle < 0) continue;
        float wgt = 1.f;
        if (h.distance > f0 && !cx.body.vertex[v]) {
            const float t = std::min(1.f, (h.distance - f0) / (f1 - f0));
            wgt = 1.f - t * t * (3.f - 2.f * t);
        }
        if (wgt == 0.f) continue;
        for (uint32_t m = 0; m < cx.M; ++m)
            for (int k = 0; k < 3; ++k) {
                double d = 0;
                for (int q = 0; q < 3; ++q) d += h.bary[q] * cx.fitted_bases[m][size_t(T[h.triangle * 3 + q]) * 3 + k];
                cx.deltas[m][size_t(v) * 3 + k] = (float)(wgt * d);
            }
    }
}

// Arms take the torso's motion only near it: an arm vertex's fields fade from full within 2% of
// the height of the torso to none at 8% (the shoulders move, the upper arms barely; scaled by a
// large calibration factor on a small-torsoed character such as CesiumMan, the template's own
// upper-arm motion would otherwise swing the arms by centimetres).
void fade_arms(Context& cx) {
    const std::vector<uint8_t>& cls = cx.out.vertex_class;
    const double H = cx.ch.height_m > 0 ? cx.ch.height_m : 1.7, d0 = 0.0, d1 = 0.05 * H;
    const std::vector<double> dist = distance_to_torso(cx.ch.positions, cls, d1);
    for (uint32_t v = 0; v < cx.N; ++v) {
        if ((BodyClass)cls[v] != BodyClass::Arm) continue;
        const double t = std::clamp((dist[v] - d0) / (d1 - d0), 0.0, 1.0), w = 1 - t * t * (3 - 2 * t);
        for (auto& f : cx.deltas)
            for (int k = 0; k < 3; ++k) f[size_t(v) * 3 + k] = (float)(f[size_t(v) * 3 + k] * w);
    }
}

bool moves(const Fields& d, uint32_t v) {
    for (const auto& f : d)
        for (int k = 0; k < 3; ++k)
            if (f[size_t(v) * 3 + k] != 0.f) return true;
    return false;
}

// Vertices the smoothing keeps exactly still: held classes (head, hands, feet, legs) the
// transfer left still, and arms more than three rings away from any moving vertex.
std::vector<uint8_t> smoothing_fixed(Context& cx, const std::vector<std::vector<uint32_t>>& nb, const std::vector<uint32_t>& weld) {
    const uint32_t N = cx.N;
    std::vector<uint8_t> fixed(N, 0);
    for (uint32_t v = 0; v < N; ++v) fixed[v] = is_held_class(cx.out.vertex_class[v]) && !moves(cx.deltas, v);
    std::vector<int> ring(N, -1);
    std::vector<uint32_t> frontier;
    for (uint32_t v = 0; v < N; ++v)
        if (weld[v] == v && moves(cx.deltas, v)) ring[v] = 0, frontier.push_back(v);
    for (int r = 1; r <= 1 && !frontier.empty(); ++r) {
        std::vector<uint32_t> next;
        for (uint32_t v : frontier)
            for (uint32_t w : nb[v])
                if (ring[w] < 0) ring[w] = r, next.push_back(w);
        frontier.swap(next);
    }
    for (uint32_t v = 0; v < N; ++v)
        if ((BodyClass)cx.out.vertex_class[v] == BodyClass::Arm && ring[weld[v]] < 0) fixed[v] = 1;
    for (uint32_t v = 0; v < N; ++v) fixed[weld[v]] |= fixed[v];
    return fixed;
}

void smooth(Context& cx) {
    std::vector<uint32_t> weld;
    const auto nb = welded_neighbours(cx.ch.positions, cx.ch.indices, weld);
    const std::vector<uint8_t> fixed = smoothing_fixed(cx, nb, weld);
    for (auto& d : cx.deltas) {
        std::vector<float> nd(d.size());
        for (uint32_t it = 0; it < cx.o.smooth_iterations; ++it) {
            for (uint32_t v = 0; v < cx.N; ++v) {
                const uint32_t r = weld[v];
                const auto& n = nb[r];
                for (int k = 0; k < 3; ++k) {
                    float& o = nd[size_t(v) * 3 + k];
                    if (fixed[r]) o = 0.f;
                    else if (n.empty()) o = d[size_t(r) * 3 + k];
                    else {
                        double acc = 0;
                        for (uint32_t w : n) acc += d[size_t(w) * 3 + k];
                        o = (float)(0.5 * d[size_t(r) * 3 + k] + 0.5 * acc / n.size());
                    }
                }
            }
            d.swap(nd);
        }
        // A still vertex stays exactly still (sparsity) when the smoothing barely reaches it.
        for (float& x : d)
            if (std::fabs(x) < 1e-7f) x = 0.f;
    }
}

}  // namespace

std::vector<std::vector<uint32_t>> welded_neighbours(const std::vector<float>& x, const std::vector<uint32_t>& tri,
                                                     std::vector<uint32_t>& weld) {
    const size_t N = x.size() / 3;
    std::vector<uint32_t> order(N);
    for (size_t i = 0; i < N; ++i) order[i] = (uint32_t)i;
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        for (int k = 0; k < 3; ++k)
            if (x[a * 3 + k] != x[b * 3 + k]) return x[a * 3 + k] < x[b * 3 + k];
        return a < b;
    });
    weld.assign(N, 0);
    for (size_t i = 0; i < N; ++i) {
        const uint32_t v = order[i];
        const bool same = i > 0 && x[v * 3] == x[order[i - 1] * 3] && x[v * 3 + 1] == x[order[i - 1] * 3 + 1] &&
                          x[v * 3 + 2] == x[order[i - 1] * 3 + 2];
        weld[v] = same ? weld[order[i - 1]] : v;
    }
    std::vector<std::vector<uint32_t>> nb(N);
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = weld[tri[t + k]], b = weld[tri[t + (k + 1) % 3]];
            if (a != b) nb[a].push_back(b), nb[b].push_back(a);
        }
    for (auto& n : nb) {
        std::sort(n.begin(), n.end());
        n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    return nb;  // indexed by welded representative
}

Status transfer_bases(Context& cx) {
    if (cx.cancelled(0.5f, "transfer")) return cx.cancel();
    closest_point_transfer(cx);
    fade_arms(cx);
    if (cx.o.smooth_iterations > 0) smooth(cx);
    cx.out.fitted_template = cx.fitted;
    return {};
}

}  // namespace pneuma::baker::bake
