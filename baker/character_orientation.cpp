// The up and forward axes of a character from its shape alone, for files whose skeleton does not
// decide them (character_internal.hpp, shape_orientation):
//  - up is the axis of the longest extent (a standing humanoid is taller than it is wide or
//    deep; where the arm span comes close, as in a T-pose, the axis whose ends differ most);
//  - the feet are at the end whose slice (the last 3% of the extent) spreads wider: two feet
//    side by side with their soles flat, against the crown of the head;
//  - forward is along the shorter of the two other extents (the arms and shoulders span
//    left-right), towards the toes: the feet slice's centroid lies ahead of the shins' (10-20%
//    of the height), because the foot reaches forward of the ankle and only a little behind it.
// Each decision states what was measured; an ambiguous one keeps the file's convention and says
// so, and --up / --forward override both.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>

#include "character_internal.hpp"

namespace pneuma::baker::detail {

namespace {

Axis axis_of(int k, bool negative) {
    static const Axis pos[3] = {Axis::PosX, Axis::PosY, Axis::PosZ}, neg[3] = {Axis::NegX, Axis::NegY, Axis::NegZ};
    return negative ? neg[k] : pos[k];
}

int axis_index(Axis a) {
    return (a == Axis::PosX || a == Axis::NegX) ? 0 : (a == Axis::PosY || a == Axis::NegY) ? 1 : 2;
}
bool axis_negative(Axis a) { return a == Axis::NegX || a == Axis::NegY || a == Axis::NegZ; }

// Spread (area of the bounding box across the up axis) of the vertices within `band` (fraction
// of the extent) of one end.
double end_spread(const std::vector<float>& x, int up, bool top, double lo, double hi, double band) {
    glm::dvec2 a(INFINITY), b(-INFINITY);
    const int u = (up + 1) % 3, w = (up + 2) % 3;
    for (size_t i = 0; i + 2 < x.size(); i += 3) {
        const double h = (x[i + up] - lo) / (hi - lo);
        if (top ? h < 1 - band : h > band) continue;
        const glm::dvec2 p(x[i + u], x[i + w]);
        a = glm::min(a, p), b = glm::max(b, p);
    }
    return a.x <= b.x ? (b.x - a.x) * (b.y - a.y) : 0.0;
}

// Mean coordinate along `axis` of the vertices between fractions f0 and f1 of the height
// (measured from the feet along `up`, sign `up_negative`).
double band_mean(const std::vector<float>& x, int up, bool up_negative, double lo, double hi, double f0, double f1, int axis) {
    double s = 0;
    size_t n = 0;
    for (size_t i = 0; i + 2 < x.size(); i += 3) {
        double h = (x[i + up] - lo) / (hi - lo);
        if (up_negative) h = 1 - h;
        if (h < f0 || h > f1) continue;
        s += x[i + axis], ++n;
    }
    return n ? s / n : 0.0;
}

}  // namespace

ShapeOrientation shape_orientation(const std::vector<float>& x, Axis given_up, Axis given_forward) {
    ShapeOrientation r;
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (size_t i = 0; i + 2 < x.size(); i += 3) {
        const glm::dvec3 p(x[i], x[i + 1], x[i + 2]);
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    const glm::dvec3 ext = hi - lo;
    char b[400];
    // Up.
    int up = 1;
    bool up_neg = false;
    if (given_up != Axis::Auto) {
        up = axis_index(given_up), up_neg = axis_negative(given_up);
        r.reason = std::string("up ") + axis_name(given_up) + " given";
    } else {
        // Candidates: the longest extent and any within 15% of it (a T-pose's arm span is about
        // its height); of those, the one whose two ends differ most (feet against head, where
        // the arms end in a hand at either side).
        const double longest = std::max({ext.x, ext.y, ext.z});
        double ratio = 0, bottom = 0, top = 0;
        for (int k = 0; k < 3; ++k) {
            if (ext[k] < 0.85 * longest) continue;
            const double b0 = end_spread(x, k, false, lo[k], hi[k], 0.03), t0 = end_spread(x, k, true, lo[k], hi[k], 0.03);
            const double q = std::max(b0, t0) / std::max(1e-30, std::min(b0, t0));
            if (q > ratio) ratio = q, up = k, bottom = b0, top = t0;
        }
        up_neg = top > bottom;  // the feet spread wider: they are at the low end of +up
        r.ambiguous_up = ratio < 1.3;
        if (r.ambiguous_up && up == 1) up_neg = false;  // keep the glTF / OBJ convention
        std::snprintf(b, sizeof b, "up %s from the shape: the longest extent (%.3g of %.3g x %.3g x %.3g units), feet at the end whose slice spreads %.2fx wider%s",
                      axis_name(axis_of(up, up_neg)), ext[up], ext.x, ext.y, ext.z, ratio, r.ambiguous_up ? " (ambiguous)" : "");
        r.reason = b;
    }
    r.up = axis_of(up, up_neg);
    // Forward.
    if (given_forward != Axis::Auto) {
        r.forward = given_forward;
        r.reason += std::string("; forward ") + axis_name(given_forward) + " given";
        return r;
    }
    const int a1 = (up + 1) % 3, a2 = (up + 2) % 3;
    const int depth = ext[a1] <= ext[a2] ? a1 : a2;  // front-back: the shorter of the two
    const double feet = band_mean(x, up, up_neg, lo[up], hi[up], 0.0, 0.03, depth);
    const double shins = band_mean(x, up, up_neg, lo[up], hi[up], 0.10, 0.20, depth);
    const double d = feet - shins, H = ext[up];
    r.ambiguous_forward = std::fabs(d) < 0.005 * H;
    bool neg = d < 0;
    if (r.ambiguous_forward) {
        // The convention: +Z forward for Y up, -Y forward for Z up (Blender's).
        neg = (up == 2) ? depth == 1 : false;
    }
    r.forward = axis_of(depth, neg);
    std::snprintf(b, sizeof b, "; forward %s from the toes: the feet lie %.3g units (%.1f%% of the height) %s of the shins%s", axis_name(r.forward),
                  std::fabs(d), 100 * std::fabs(d) / std::max(1e-30, H), d >= 0 ? "on the + side" : "on the - side",
                  r.ambiguous_forward ? " (ambiguous: the file's convention kept)" : "");
    r.reason += b;
    return r;
}

}  // namespace pneuma::baker::detail
