// The template onto the character (transfer path): uniform scale by height, feet on the floor,
// torso centres over each other, then each arm and leg turned about its root and stretched along
// its axis so that its root -> tip segment lies on the character's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

using glm::dvec3;
constexpr double kMinTurnDeg = 15.0;

struct Box {
    dvec3 lo{INFINITY}, hi{-INFINITY};
};
Box box_of(const std::vector<float>& x) {
    Box b;
    for (size_t i = 0; i + 2 < x.size(); i += 3) {
        const dvec3 p(x[i], x[i + 1], x[i + 2]);
        b.lo = glm::min(b.lo, p), b.hi = glm::max(b.hi, p);
    }
    return b;
}

// Centre (x, z) of the vertices of class torso (all vertices when `cls` is null) in a height band.
void band_centre(const std::vector<float>& x, float lo, float hi, const std::vector<uint8_t>* cls, double c[2]) {
    double sx = 0, sz = 0;
    size_t k = 0;
    for (size_t v = 0; v * 3 + 2 < x.size(); ++v) {
        const float y = x[v * 3 + 1];
        if (y < lo || y > hi || (cls && (*cls)[v] != (uint8_t)BodyClass::Torso)) continue;
        sx += x[v * 3], sz += x[v * 3 + 2], ++k;
    }
    c[0] = k ? sx / k : 0, c[1] = k ? sz / k : 0;
}

// Root -> tip segment of one limb: the principal axis of its arm or leg vertices with the hand
// or foot, pointing outwards and down for arms and down for legs; root and tip are the
// centroids of the proximal and distal tenths along it. Needs no hand or foot class (an
// A-pose arm a first round classified only near the shoulder still gives its direction).
struct Limb {
    bool arm = false, left = false;
    uint8_t body = 0, tip = 0;
    const char* name = "";
};
bool limb_segment(const Limb& l, const std::vector<float>& x, const std::vector<uint8_t>& c, double centre_x, dvec3& root, dvec3& end) {
    auto in = [&](size_t v) { return (x[v * 3] > centre_x) == l.left && (c[v] == l.body || c[v] == l.tip); };
    const size_t n = c.size();
    dvec3 mu(0);
    size_t nl = 0;
    for (size_t v = 0; v < n; ++v)
        if (in(v)) mu += dvec3(x[v * 3], x[v * 3 + 1], x[v * 3 + 2]), ++nl;
    if (nl < 12) return false;
    mu /= (double)nl;
    glm::dmat3 C(0.0);
    for (size_t v = 0; v < n; ++v)
        if (in(v)) {
            const dvec3 d = dvec3(x[v * 3], x[v * 3 + 1], x[v * 3 + 2]) - mu;
            C += glm::outerProduct(d, d);
        }
    const dvec3 ref(l.arm ? (l.left ? 1.0 : -1.0) : 0.0, -1.0, 0.0);
    dvec3 dir = ref;
    for (int it = 0; it < 60; ++it) {  // power iteration
        const dvec3 q = C * dir;
        if (glm::length(q) < 1e-12) return false;
        dir = glm::normalize(q);
    }
    if (glm::dot(dir, ref) < 0) dir = -dir;
    double tmin = INFINITY, tmax = -INFINITY;
    auto proj = [&](size_t v) { return glm::dot(dvec3(x[v * 3], x[v * 3 + 1], x[v * 3 + 2]) - mu, dir); };
    for (size_t v = 0; v < n; ++v)
        if (in(v)) tmin = std::min(tmin, proj(v)), tmax = std::max(tmax, proj(v));
    dvec3 rs(0), es(0);
    size_t nr = 0, ne = 0;
    for (size_t v = 0; v < n; ++v) {
        if (!in(v)) continue;
        const double t = proj(v);
        const dvec3 p(x[v * 3], x[v * 3 + 1], x[v * 3 + 2]);
        if (t <= tmin + 0.1 * (tmax - tmin)) rs += p, ++nr;
        if (t >= tmax - 0.1 * (tmax - tmin)) es += p, ++ne;
    }
    if (!nr || !ne) return false;
    root = rs / (double)nr, end = es / (double)ne;
    return tmax - tmin > 1e-3;
}

// Turns and stretches one template limb onto the character's segment. Returns false when the segments are
// missing or more than 90 degrees apart (classes too unreliable to turn a limb).
bool align_limb(Context& cx, const Limb& l, bool stretch_now) {
    dvec3 rt, et, rc, ec;
    if (!limb_segment(l, cx.fitted, cx.tpl_vclass, cx.torso_centre[0], rt, et) ||
        !limb_segment(l, cx.ch.positions, cx.out.vertex_class, cx.torso_centre[0], rc, ec))
        return false;
    const double lt = glm::length(et - rt), lc = glm::length(ec - rc);
    const dvec3 ut = (et - rt) / lt, uc = (ec - rc) / lc;
    const double cs = glm::dot(ut, uc);
    if (cs < 0) return false;
    // Limbs already within 15 degrees and 10% of the character's are left to the non-rigid fit:
    // turning them about a root estimated from the classes would only bend the hips and
    // shoulders (the legs of a body in the template's own pose).
    const double angle = std::atan2(glm::length(glm::cross(ut, uc)), cs) * 180.0 / M_PI;
    if (angle < kMinTurnDeg && (!l.arm || std::fabs(lc / lt - 1) < 0.1)) return true;
    const dvec3 ax = glm::cross(ut, uc);
    const double sn = glm::length(ax);
    // Rotation taking ut to uc (Rodrigues), about the limb's root.
    const glm::dmat3 R = sn > 1e-9 ? glm::dmat3(glm::rotate(glm::dmat4(1.0), std::atan2(sn, cs), ax / sn)) : glm::dmat3(1.0);
    // The stretch along the limb: a height-scaled template's limbs are within a few percent of a
    // human character's, and the segments estimated from the classes are not that precise (a
    // foot or buttock classified differently moves an end by centimetres): legs by at most 10%,
    // arms (whose classes reach the hand reliably) by at most 25%. The non-rigid fit does the rest.
    const double most = l.arm ? 0.25 : 0.10;
    const double stretch = stretch_now ? std::clamp(lc / lt, 1 - most, 1 + most) : 1.0;
    for (size_t v = 0; v < cx.TV; ++v) {
        if ((cx.fitted[v * 3] > cx.torso_centre[0]) != l.left || (cx.tpl_vclass[v] != l.body && cx.tpl_vclass[v] != l.tip)) continue;
        const dvec3 p(cx.fitted[v * 3], cx.fitted[v * 3 + 1], cx.fitted[v * 3 + 2]);
        const dvec3 y = p - rt;
        const double t = glm::dot(y, ut);
        // Blend from the root (kept where it joins the torso) to the full turn.
        const double f = std::clamp((t / lt + 0.05) / 0.3, 0.0, 1.0), w = f * f * (3 - 2 * f);
        const dvec3 full = rc + R * (y + (stretch - 1) * t * ut);
        const dvec3 q = p + w * (full - p);
        for (int k = 0; k < 3; ++k) cx.fitted[v * 3 + k] = (float)q[k];
    }
    return true;
}

// The crotch height of a mesh: the lowest height from which its cross-section near the torso
// centre (within 6% of the height of it, along x) is one piece, above heights where it is two
// (the legs). NaN when not found.
double crotch_height(const std::vector<float>& x, const std::vector<uint32_t>& tri, double centre_x, double y0, double H) {
    const double half = 0.06 * H, gap = 0.003 * H;
    bool legs = false;
    for (double f = 0.25; f < 0.7; f += 0.0025) {
        const double y = y0 + f * H;
        std::vector<std::pair<double, double>> iv;
        for (size_t t = 0; t + 2 < tri.size(); t += 3) {
            double lo = 1e300, hi = -1e300;
            int hits = 0;
            for (int e = 0; e < 3; ++e) {
                const float* a = &x[size_t(tri[t + e]) * 3];
                const float* b = &x[size_t(tri[t + (e + 1) % 3]) * 3];
                if ((a[1] - y) * (b[1] - y) > 0 || a[1] == b[1]) continue;
                const double u = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                lo = std::min(lo, u), hi = std::max(hi, u), ++hits;
            }
            if (hits >= 2 && hi > centre_x - half && lo < centre_x + half) iv.emplace_back(lo, hi);
        }
        std::sort(iv.begin(), iv.end());
        int pieces = 0;
        double end = -1e300;
        for (auto [lo, hi] : iv) {
            if (lo > end + gap) ++pieces;
            end = std::max(end, hi);
        }
        if (pieces == 2) legs = true;
        if (pieces == 1 && legs) return y;
    }
    return NAN;
}

// The neck's height: where the mesh's cross-section near the torso centre (within 12% of the
// height of it, along x) is narrowest between 75% and 97% of the height. NaN when not found.
double neck_height(const std::vector<float>& x, const std::vector<uint32_t>& tri, double centre_x, double y0, double H) {
    const double half = 0.12 * H;
    double best = INFINITY, best_y = NAN;
    for (double f = 0.75; f < 0.97; f += 0.0025) {
        const double y = y0 + f * H;
        double lo = 1e300, hi = -1e300;
        for (size_t t = 0; t + 2 < tri.size(); t += 3)
            for (int e = 0; e < 3; ++e) {
                const float* a = &x[size_t(tri[t + e]) * 3];
                const float* b = &x[size_t(tri[t + (e + 1) % 3]) * 3];
                if ((a[1] - y) * (b[1] - y) > 0 || a[1] == b[1]) continue;
                const double u = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if (std::fabs(u - centre_x) < half) lo = std::min(lo, u), hi = std::max(hi, u);
            }
        if (hi > lo && hi - lo < best) best = hi - lo, best_y = y;
    }
    return best_y;
}

}  // namespace

Status align_template(Context& cx) {
    const BreathingModelView& m = cx.model;
    const Character& ch = cx.ch;
    BakeReport& rep = cx.out.report;
    const Box cb = box_of(ch.positions), tb = box_of(m.vertices);
    const double ch_h = cb.hi.y - cb.lo.y, tp_h = tb.hi.y - tb.lo.y;
    cx.scale = ch_h / std::max(1e-6, tp_h);
    double tc[2];
    band_centre(ch.positions, (float)(cb.lo.y + 0.55 * ch_h), (float)(cb.lo.y + 0.8 * ch_h), cx.by_skin ? &cx.out.vertex_class : nullptr,
                cx.torso_centre);
    band_centre(m.vertices, (float)(tb.lo.y + 0.55 * tp_h), (float)(tb.lo.y + 0.8 * tp_h), &cx.tpl_vclass, tc);
    // Heights: piecewise linear through the crotch and the neck (a character with shorter legs, a
    // longer torso or a bigger head than the template's, CesiumMan's, keeps its crotch where its
    // legs meet and its neck under its head), uniform where they are not found.
    // Landmarks, found by the same code on both meshes: the floor, the crotch, the neck, the top.
    std::vector<std::pair<double, double>> marks = {{tb.lo.y, cb.lo.y}};  // (template y, character y)
    const double crotch_c = crotch_height(ch.positions, ch.indices, cx.torso_centre[0], cb.lo.y, ch_h);
    const double crotch_t = crotch_height(m.vertices, m.triangles, tc[0], tb.lo.y, tp_h);
    const bool piecewise = std::isfinite(crotch_c) && std::isfinite(crotch_t);
    const double neck_c = neck_height(ch.positions, ch.indices, cx.torso_centre[0], cb.lo.y, ch_h);
    const double neck_t = neck_height(m.vertices, m.triangles, tc[0], tb.lo.y, tp_h);
    const bool with_neck = piecewise && std::isfinite(neck_c) && std::isfinite(neck_t) && neck_c > crotch_c && neck_t > crotch_t;
    if (piecewise) marks.push_back({crotch_t, crotch_c});
    if (with_neck) marks.push_back({neck_t, neck_c});
    marks.push_back({tb.hi.y, cb.hi.y});
    auto height = [&](double y) {
        if (!piecewise) return cb.lo.y + (y - tb.lo.y) * cx.scale;
        size_t i = 1;
        while (i + 1 < marks.size() && y > marks[i].first) ++i;
        const auto [t0, c0] = marks[i - 1];
        const auto [t1, c1] = marks[i];
        return c0 + (y - t0) * (c1 - c0) / (t1 - t0);
    };
    cx.fitted.resize(cx.TV * 3);
    for (size_t v = 0; v < cx.TV; ++v) {
        cx.fitted[v * 3] = (float)(cx.torso_centre[0] + (m.vertices[v * 3] - tc[0]) * cx.scale);
        cx.fitted[v * 3 + 1] = (float)height(m.vertices[v * 3 + 1]);
        cx.fitted[v * 3 + 2] = (float)(cx.torso_centre[1] + (m.vertices[v * 3 + 2] - tc[1]) * cx.scale);
    }
    if (piecewise) {
        char b[200];
        std::snprintf(b, sizeof b, "crotch at %.1f%% of the height (the template's at %.1f%%), neck at %.1f%% (%.1f%%): heights mapped through them",
                      100 * (crotch_c - cb.lo.y) / ch_h, 100 * (crotch_t - tb.lo.y) / tp_h, with_neck ? 100 * (neck_c - cb.lo.y) / ch_h : NAN,
                      with_neck ? 100 * (neck_t - tb.lo.y) / tp_h : NAN);
        rep.notes.push_back(b);
    }
    char note[160];
    std::snprintf(note, sizeof note, "template scaled by %.4f to the character's height (%.3f m)", cx.scale, ch_h);
    rep.notes.push_back(note);
    if (!cx.by_skin) classes_from_template(cx, cx.fitted);
    if (!cx.o.fit_limbs) return {};
    // Limb segments, twice without a skin: shape-based classes are redone against the turned
    // template in between, and the stretch waits for the last round.
    const int rounds = cx.by_skin ? 1 : 2;
    const Limb limbs[4] = {{true, true, (uint8_t)BodyClass::Arm, (uint8_t)BodyClass::Hand, "left arm"},
                           {true, false, (uint8_t)BodyClass::Arm, (uint8_t)BodyClass::Hand, "right arm"},
                           {false, true, (uint8_t)BodyClass::Leg, (uint8_t)BodyClass::Foot, "left leg"},
                           {false, false, (uint8_t)BodyClass::Leg, (uint8_t)BodyClass::Foot, "right leg"}};
    uint32_t aligned = 0;
    std::string skipped;
    for (int round = 0; round < rounds; ++round) {
        aligned = 0, skipped.clear();
        for (const Limb& l : limbs) {
            if (align_limb(cx, l, round + 1 == rounds)) ++aligned;
            else skipped += std::string(skipped.empty() ? "" : ", ") + l.name;
        }
        if (!cx.by_skin) classes_from_template(cx, cx.fitted);
    }
    rep.notes.push_back("limbs: " + std::to_string(aligned) + " of 4 aligned to the character's segments" +
                        (skipped.empty() ? std::string() : " (not aligned: " + skipped + ")"));
    return {};
}

}  // namespace pneuma::baker::bake
