// The bake's view of a model (bake.hpp, BreathingModelView): validation and the weight table's
// interpolation, the runtime's (uniform Catmull-Rom over s, linear in v, clamped).
#include <algorithm>
#include <cmath>
#include <string>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/joint_map.hpp"

namespace pneuma::baker {

namespace {

std::string itos(uint64_t v) { return std::to_string(v); }

}  // namespace

Status validate_model_view(const BreathingModelView& m) {
    const std::string at = m.name + ": ";
    const size_t V = m.vertices.size() / 3, T = m.triangles.size() / 3;
    if (V < 4 || m.vertices.size() % 3) return Status::error(at + "template.vertices: fewer than 4 vertices or not xyz");
    if (T < 4 || m.triangles.size() % 3) return Status::error(at + "template.triangles: fewer than 4 triangles or not a triangle list");
    for (uint32_t i : m.triangles)
        if (i >= V) return Status::error(at + "template.triangles: index " + itos(i) + " out of range (" + itos(V) + " vertices)");
    for (float x : m.vertices)
        if (!std::isfinite(x)) return Status::error(at + "template.vertices: a coordinate is not finite");
    if (m.part.size() != T || m.region.size() != T) return Status::error(at + "template.part/region: one label per triangle expected");
    for (uint8_t p : m.part)
        if (p >= m.part_names.size()) return Status::error(at + "template.part: label " + itos(p) + " has no name");
    bool chest = false, stomach = false;
    for (uint8_t r : m.region) {
        if (r > kRegionStomach) return Status::error(at + "template.region: unknown label " + itos(r));
        chest |= r == kRegionChest, stomach |= r == kRegionStomach;
    }
    if (!chest || !stomach) return Status::error(at + "template.region: both a chest and a stomach region are needed");
    for (uint32_t a : m.anchor)
        if (a >= V) return Status::error(at + "template.anchor: vertex " + itos(a) + " out of range");
    if (m.basis_count == 0 || m.displacement.size() != m.basis_count)
        return Status::error(at + "displacement: " + itos(m.displacement.size()) + " fields for " + itos(m.basis_count) + " components");
    for (uint32_t c = 0; c < m.basis_count; ++c) {
        if (m.displacement[c].size() != V * 3) return Status::error(at + "displacement[" + itos(c) + "]: not one xyz per template vertex");
        for (float x : m.displacement[c])
            if (!std::isfinite(x)) return Status::error(at + "displacement[" + itos(c) + "]: not finite");
    }
    if (!m.gradients.empty()) {
        if (m.gradients.size() != m.basis_count) return Status::error(at + "gradients: one G_m per component expected");
        for (uint32_t c = 0; c < m.basis_count; ++c)
            if (m.gradients[c].size() != T * 9) return Status::error(at + "gradients[" + itos(c) + "]: not 9 floats per triangle");
    }
    if (m.s_knots < 2 || m.table.size() != size_t(m.s_knots) * m.basis_count * 2)
        return Status::error(at + "table: expected s_knots (>= 2) x basis_count x 2 floats");
    for (float x : m.table)
        if (!std::isfinite(x)) return Status::error(at + "table: not finite");
    if (!(m.s_min < m.s_max) || !(m.v_min < m.v_max)) return Status::error(at + "table: empty s or v range");
    for (const RawPoseJoint& j : m.pose) {
        CanonicalJoint cj;
        if (!canonical_joint_from_name(j.name, &cj)) return Status::error(at + "pose: '" + j.name + "' is not a canonical joint name");
    }
    return {};
}

void model_view_weights(const BreathingModelView& m, double s, double v, double* out) {
    const uint32_t K = m.s_knots, M = m.basis_count;
    s = std::clamp(s, (double)m.s_min, (double)m.s_max);
    v = std::clamp(v, (double)m.v_min, (double)m.v_max);
    const double u = (s - m.s_min) / (m.s_max - m.s_min) * (K - 1);
    const int i = std::min((int)K - 2, (int)std::floor(u));
    const double t = u - i;
    auto knot = [&](int k, uint32_t b) {
        auto at = [&](int kk) { return (double)m.table[(size_t(kk) * M + b) * 2] + v * m.table[(size_t(kk) * M + b) * 2 + 1]; };
        if (k < 0) return 2 * at(0) - at(1);
        if (k >= (int)K) return 2 * at(K - 1) - at(K - 2);
        return at(k);
    };
    for (uint32_t b = 0; b < M; ++b) {
        const double p0 = knot(i - 1, b), p1 = knot(i, b), p2 = knot(i + 1, b), p3 = knot(i + 2, b);
        out[b] = 0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t + (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
    }
}

}  // namespace pneuma::baker
