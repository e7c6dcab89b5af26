// The bake: a breathing model onto one character (bake.hpp, docs/characters.md).
#include "pneuma/baker/bake.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bake_internal.hpp"
#include "character_internal.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/joint_map.hpp"
#include "pneuma/baker/template_mesh.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {

using detail::ClosestHit;
using detail::TriangleGrid;

namespace {

std::string itos(uint64_t v) { return std::to_string(v); }

bool contains(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

}  // namespace

// ---- Model view ------------------------------------------------------------------------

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

BodyClass body_class_of_part(const std::string& n0) {
    std::string n = n0;
    for (char& c : n) c = (char)std::tolower((unsigned char)c);
    if (contains(n, "head") || contains(n, "face") || contains(n, "skull")) return BodyClass::Head;
    if (contains(n, "hand") || contains(n, "finger") || contains(n, "thumb") || contains(n, "wrist") || contains(n, "palm"))
        return BodyClass::Hand;
    if (contains(n, "foot") || contains(n, "toe") || contains(n, "ankle")) return BodyClass::Foot;
    if (contains(n, "arm") || contains(n, "elbow")) return BodyClass::Arm;
    if (contains(n, "leg") || contains(n, "thigh") || contains(n, "shin") || contains(n, "calf") || contains(n, "knee"))
        return BodyClass::Leg;
    return BodyClass::Torso;
}

const char* body_class_name(BodyClass c) {
    switch (c) {
        case BodyClass::Torso: return "torso";
        case BodyClass::Head: return "head";
        case BodyClass::Arm: return "arm";
        case BodyClass::Hand: return "hand";
        case BodyClass::Leg: return "leg";
        case BodyClass::Foot: return "foot";
    }
    return "?";
}

namespace {

constexpr int kClassCount = 6;

BodyClass class_of_joint(CanonicalJoint j) {
    switch (j) {
        case CanonicalJoint::head: return BodyClass::Head;
        case CanonicalJoint::shoulder_l: case CanonicalJoint::shoulder_r: case CanonicalJoint::elbow_l: case CanonicalJoint::elbow_r:
            return BodyClass::Arm;
        case CanonicalJoint::wrist_l: case CanonicalJoint::wrist_r: return BodyClass::Hand;
        case CanonicalJoint::hip_l: case CanonicalJoint::hip_r: case CanonicalJoint::knee_l: case CanonicalJoint::knee_r:
            return BodyClass::Leg;
        case CanonicalJoint::ankle_l: case CanonicalJoint::ankle_r: return BodyClass::Foot;
        default: return BodyClass::Torso;
    }
}

// Per-vertex classes of a character from its skin: the dominant joint's nearest mapped ancestor.
bool classify_by_skin(const Character& c, const JointMapping& jm, std::vector<uint8_t>& cls) {
    std::vector<int> node_class(c.nodes.size(), -1);
    for (uint32_t j = 0; j < kCanonicalJointCount; ++j)
        if (jm.node[j] >= 0 && jm.node[j] < (int)c.nodes.size()) node_class[jm.node[j]] = (int)class_of_joint((CanonicalJoint)j);
    auto resolve = [&](int n) {
        for (int guard = 0; n >= 0 && guard < 1000; ++guard, n = c.nodes[n].parent)
            if (node_class[n] >= 0) return node_class[n];
        return (int)BodyClass::Torso;
    };
    cls.assign(c.vertex_count(), (uint8_t)BodyClass::Torso);
    bool any = false;
    for (const CharacterPrimitive& p : c.primitives) {
        if (!p.has_skin || p.skin < 0) continue;
        const CharacterSkin& sk = c.skins[p.skin];
        for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
            int best = 0;
            for (int k = 1; k < 4; ++k)
                if (c.weights[size_t(v) * 4 + k] > c.weights[size_t(v) * 4 + best]) best = k;
            const uint16_t j = c.joints[size_t(v) * 4 + best];
            if (j < sk.joints.size()) cls[v] = (uint8_t)resolve(sk.joints[j]);
            any = true;
        }
    }
    return any;
}

// Shape-based facing for characters without a usable skeleton: the wider horizontal extent is
// left-right, and the feet point forward (the lowest band of vertices lies ahead of the shins).
// Returns the yaw (quarter turns about +Y) that turns the character to face +Z.
int facing_quarter_turns(const Character& c, std::string& why) {
    const uint32_t N = c.vertex_count();
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < N; ++v)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c.positions[v * 3 + k]), hi[k] = std::max(hi[k], c.positions[v * 3 + k]);
    const bool sideways = (hi[2] - lo[2]) > 1.15f * (hi[0] - lo[0]);
    const int axis = sideways ? 0 : 2;
    const float h = hi[1] - lo[1];
    double feet = 0, shins = 0;
    size_t nf = 0, ns = 0;
    for (uint32_t v = 0; v < N; ++v) {
        const float y = c.positions[v * 3 + 1] - lo[1];
        if (y < 0.03f * h) feet += c.positions[v * 3 + axis], ++nf;
        else if (y > 0.1f * h && y < 0.2f * h) shins += c.positions[v * 3 + axis], ++ns;
    }
    const double d = (nf && ns) ? feet / nf - shins / ns : 0.0;
    const bool positive = !(d < -0.005 * h);  // ambiguous: keep the format's convention
    char b[200];
    std::snprintf(b, sizeof b, "facing from the shape: left-right along %s, toes %.1f mm along %s%s", sideways ? "Z" : "X", std::fabs(d) * 1e3,
                  positive ? "+" : "-", sideways ? "X" : "Z");
    why = b;
    if (!sideways) return positive ? 0 : 2;
    return positive ? 3 : 1;  // facing +X: turn -90 degrees; facing -X: +90 degrees
}

// Rotation about +Y by q quarter turns applied to xyz triples: x' = x cos + z sin, z' = -x sin + z cos.
void yaw_rotate(std::vector<float>& a, int q) {
    const int c = (q % 4 == 0) ? 1 : (q % 4 == 2) ? -1 : 0, s = (q % 4 == 1) ? 1 : (q % 4 == 3) ? -1 : 0;
    for (size_t i = 0; i + 2 < a.size(); i += 3) {
        const float x = a[i], z = a[i + 2];
        a[i] = c * x + s * z;
        a[i + 2] = -s * x + c * z;
    }
}

// Vertex neighbours over the triangles, with vertices at the same position welded (UV and
// normal seams split vertices that are one point of the surface).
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

// Whether a triangle mesh is closed and consistently oriented once vertices at the same position
// are welded: every directed edge appears once and its reverse once.
bool closed_after_weld(const std::vector<float>& x, const std::vector<uint32_t>& tri) {
    std::vector<uint32_t> weld;
    welded_neighbours(x, tri, weld);
    std::vector<std::pair<uint32_t, uint32_t>> e;
    e.reserve(tri.size());
    for (size_t t = 0; t + 2 < tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = weld[tri[t + k]], b = weld[tri[t + (k + 1) % 3]];
            if (a == b) return false;
            e.emplace_back(a, b);
        }
    std::sort(e.begin(), e.end());
    for (size_t i = 0; i < e.size(); ++i) {
        if (i + 1 < e.size() && e[i] == e[i + 1]) return false;
        if (!std::binary_search(e.begin(), e.end(), std::make_pair(e[i].second, e[i].first))) return false;
    }
    return !e.empty();
}

struct Surface {
    std::vector<float> x;
    std::vector<uint32_t> tri;
    std::vector<uint8_t> region;
    std::vector<std::vector<float>> d;  // per basis, V x 3
};

// The chest share on a measurement surface: the project's one definition (template_mesh.hpp,
// TorsoRegions and chest_share: closed chest and stomach regions, paper sections 3.1 and 6.2),
// on any topology with per-triangle regions (the template's, or a closed character's labelled
// from the fitted template).
struct TorsoRef {
    TorsoRegions regions;
    double v0 = 0;      // rest volume, litres
    TorsoVolumes rest;  // rest chest and stomach volumes
};

void torso_ref(const Surface& s, TorsoRef& t) {
    t.regions.init(s.tri.data(), s.tri.size() / 3, s.region.data(), s.x.data(), s.x.size() / 3);
    t.v0 = triangle_mesh_volume_l(s.x, s.tri);
    t.rest = t.regions.volumes_l(s.x.data());
}

struct Measure {
    double dv = 0, chest = 0, torso = 0;  // litres: mesh, chest region, chest + stomach regions
    double share = 0;                     // chest_share(rest, now): chest / torso, NaN when torso = 0
};

Measure measure_positions(const std::vector<float>& x, const Surface& s, const TorsoRef& t) {
    Measure r;
    r.dv = triangle_mesh_volume_l(x, s.tri) - t.v0;
    const TorsoVolumes now = t.regions.volumes_l(x.data());
    r.chest = now.chest_l - t.rest.chest_l;
    r.torso = now.torso_l() - t.rest.torso_l();
    r.share = chest_share(t.rest, now);
    return r;
}

Measure measure(const Surface& s, const std::vector<double>& w, const TorsoRef& t, std::vector<float>& tmp) {
    tmp = s.x;
    for (size_t m = 0; m < s.d.size(); ++m) {
        if (w[m] == 0) continue;
        const float wm = (float)w[m];
        for (size_t i = 0; i < tmp.size(); ++i) tmp[i] += wm * s.d[m][i];
    }
    return measure_positions(tmp, s, t);
}

// Linearised volume and chest responses of each basis at unit weight (central differences).
void linear_response(const Surface& S, std::vector<double>& gV, std::vector<double>& gC) {
    const size_t M = S.d.size();
    TorsoRef torso;
    torso_ref(S, torso);
    std::vector<float> tmp;
    gV.assign(M, 0), gC.assign(M, 0);
    for (size_t m = 0; m < M; ++m) {
        std::vector<double> w(M, 0.0);
        w[m] = 1e-2;
        const Measure a = measure(S, w, torso, tmp);
        w[m] = -1e-2;
        const Measure b = measure(S, w, torso, tmp);
        gV[m] = (a.dv - b.dv) / 2e-2, gC[m] = (a.chest - b.chest) / 2e-2;
    }
}

// Calibrated weights at (s, v): w = lambda * w0 + mu * d (or, when w0 vanishes, alpha * g + mu * d
// with g the volume gradient direction) solving dV = v and dChest = s v (Newton, numeric Jacobian).
std::vector<double> calibrate_point(const Surface& S, const std::vector<double>& w0, const std::vector<double>& dirV,
                                    const std::vector<double>& dirD, double s, double v, const TorsoRef& torso,
                                    bool chest_control, std::vector<float>& tmp, double* err) {
    const size_t M = w0.size();
    double n0 = 0;
    for (double x : w0) n0 += x * x;
    const std::vector<double>& a = n0 > 1e-18 ? w0 : dirV;
    double p[2] = {n0 > 1e-18 ? 1.0 : 0.0, 0.0};
    if (n0 <= 1e-18 && v == 0) {
        *err = 0;
        return std::vector<double>(M, 0.0);
    }
    auto make = [&](const double q[2]) {
        std::vector<double> w(M);
        for (size_t m = 0; m < M; ++m) w[m] = q[0] * a[m] + q[1] * dirD[m];
        return w;
    };
    auto F = [&](const double q[2], double f[2]) {
        const Measure r = measure(S, make(q), torso, tmp);
        f[0] = r.dv - v;
        f[1] = r.chest - s * r.torso;  // chest share s (template_mesh.hpp)
    };
    double f[2];
    F(p, f);
    for (int it = 0; it < 12; ++it) {
        if (std::fabs(f[0]) < 1e-6 && (!chest_control || std::fabs(f[1]) < 1e-6)) break;
        const double h0 = 1e-4 * std::max(1.0, std::fabs(p[0])), h1 = 1e-4 * std::max(1.0, std::fabs(p[1]));
        double q[2] = {p[0] + h0, p[1]}, fa[2], fb[2];
        F(q, fa);
        q[0] = p[0], q[1] = p[1] + h1;
        F(q, fb);
        const double J00 = (fa[0] - f[0]) / h0, J10 = (fa[1] - f[1]) / h0, J01 = (fb[0] - f[0]) / h1, J11 = (fb[1] - f[1]) / h1;
        double dp0, dp1;
        const double det = J00 * J11 - J01 * J10;
        if (chest_control && std::fabs(det) > 1e-12) {
            dp0 = (-f[0] * J11 + f[1] * J01) / det;
            dp1 = (-J00 * f[1] + J10 * f[0]) / det;
        } else if (std::fabs(J00) > 1e-12) {
            dp0 = -f[0] / J00, dp1 = 0;
        } else {
            break;
        }
        p[0] += dp0, p[1] += dp1;
        F(p, f);
    }
    *err = std::fabs(f[0]);
    return make(p);
}

}  // namespace

// ---- Report ------------------------------------------------------------------------------

std::string BakeReport::json() const {
    nlohmann::ordered_json j;
    j["model"] = model;
    j["character"] = character;
    j["path"] = path;
    j["alignment"] = alignment;
    j["joint_convention"] = joint_convention;
    j["measurement"] = measurement;
    j["table"] = table;
    j["vertex_count"] = vertex_count;
    j["affected_count"] = affected_count;
    j["basis_count"] = basis_count;
    j["pose_joints"] = pose_joints;
    j["storage"] = storage == PN_STORAGE_INT16 ? "int16" : "float32";
    j["max_quantization_error_m"] = max_quantization_error_m;
    j["lod_error_mm"] = lod_error_mm;
    j["rest_volume_l"] = rest_volume_l;
    j["fidelity"] = {{"max_volume_error", max_volume_error},
                     {"max_chest_share_error", max_chest_share_error},
                     {"max_extremity_motion_mm", max_extremity_motion_mm},
                     {"max_roughness_mm", max_roughness_mm},
                     {"max_displacement_mm", max_displacement_mm},
                     {"fit_rms_mm", fit_rms_mm},
                     {"limb_fit_rms_mm", limb_fit_rms_mm},
                     {"collapse_error_mm", collapse_error_mm}};
    j["heatmaps"] = {{"v_l", heatmap_v_l}, {"max_mm", heatmap_max_mm}};
    j["calibration"] = {{"scale_min", calibration_scale_min}, {"scale_max", calibration_scale_max}, {"correction", calibration_correction}};
    j["notes"] = notes;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string BakeReport::text() const {
    char b[2048];
    std::snprintf(b, sizeof b,
                  "bake of %s onto %s\n"
                  "  path %s, alignment %s (joints: %s), measured on the %s, table %s\n"
                  "  %u vertices, %u affected, %u bases, %u pose joints, storage %s (quantization <= %.3g mm)\n"
                  "  rest volume %.3f L\n"
                  "  volume change: max error %.2f%% of max(|v|, 0.5 L)\n"
                  "  chest share:   max error %.4f (|v| >= 0.5 L)\n"
                  "  hands, feet, head: max motion %.4f mm\n"
                  "  smoothness: max |delta - mean of neighbours| %.4f mm at v_max (max displacement %.2f mm)\n"
                  "  fit of the template torso: rms %.2f mm, limbs: rms %.2f mm\n"
                  "  collapse (pn_collapse, A + v B): max error %.3f mm\n"
                  "  calibration: model weights scaled by %.3g..%.3g, chest correction up to %.0f%% of the weights\n",
                  model.c_str(), character.c_str(), path.c_str(), alignment.c_str(), joint_convention.c_str(), measurement.c_str(),
                  table.c_str(), vertex_count, affected_count, basis_count, pose_joints, storage == PN_STORAGE_INT16 ? "int16" : "float32",
                  max_quantization_error_m * 1e3, rest_volume_l, max_volume_error * 100, max_chest_share_error, max_extremity_motion_mm,
                  max_roughness_mm, max_displacement_mm, fit_rms_mm, limb_fit_rms_mm, collapse_error_mm, calibration_scale_min, calibration_scale_max,
                  calibration_correction * 100);
    std::string s = b;
    if (heatmap_max_mm > 0) {
        std::snprintf(b, sizeof b, "  heat maps: maximum inhale v = %.2f L, colour scale 0 .. %.2f mm\n", heatmap_v_l, heatmap_max_mm);
        s += b;
    }
    s += "  level of detail (error in mm when only the first k bases are used):";
    for (size_t k = 0; k < lod_error_mm.size(); ++k) {
        std::snprintf(b, sizeof b, " k=%zu: %.3f", k, lod_error_mm[k]);
        s += b;
    }
    s += "\n";
    for (const std::string& n : notes) s += "  note: " + n + "\n";
    return s;
}

// ---- The bake ------------------------------------------------------------------------------

Status bake_character(const BreathingModelView& model, const Character& ch0, const BakeOptions& o, const Progress& progress,
                      BakeResult& out) {
    const auto t_start = std::chrono::steady_clock::now();
    out = BakeResult{};
    BakeReport& rep = out.report;
    rep.model = model.name;
    rep.character = ch0.source;
    if (Status s = validate_model_view(model); !s) return s;
    if (Status s = validate_character(ch0); !s) return s;
    const std::string at = ch0.source + ": ";
    const uint32_t N = ch0.vertex_count(), M = model.basis_count;
    const size_t TV = model.vertices.size() / 3, TT = model.triangles.size() / 3;
    auto cancelled = [&](float f, const char* stage) { return !progress.report(f, stage); };
    if (cancelled(0.f, "align")) return Status::error(at + "cancelled");

    // Skeleton.
    JointMapping jm;
    UserJointMap user;
    if (!o.joint_map_path.empty())
        if (Status s = load_user_joint_map(o.joint_map_path, user); !s) return s;
    const bool mapped = o.use_skeleton && !ch0.skins.empty() && (bool)map_joints(ch0, o.joint_map_path.empty() ? nullptr : &user, jm);
    rep.joint_convention = ch0.skins.empty() ? "no skin" : jm.convention;
    if (!ch0.skins.empty() && !mapped) rep.notes.push_back("skeleton not used: " + jm.report);

    const bool same_topology = N == TV && ch0.indices == model.triangles;
    bool exact = o.path == BakePath::Exact || (o.path == BakePath::Auto && same_topology);
    // Without a skeleton the facing comes from the shape; the bake then works on a turned copy
    // and turns the deltas back at the end.
    int yaw = 0;
    Character turned;
    if (!exact && !mapped) {
        std::string why;
        yaw = facing_quarter_turns(ch0, why);
        rep.notes.push_back(why);
        if (yaw) {
            turned = ch0;
            yaw_rotate(turned.positions, yaw);
            yaw_rotate(turned.normals, yaw);
        }
    }
    const Character& ch = yaw ? turned : ch0;
    if (exact && !same_topology)
        return Status::error(at + "the exact path needs the template's topology (" + itos(TV) + " vertices, " + itos(TT) +
                             " triangles in the template's order); the character has " + itos(N) + " vertices, " +
                             itos(ch.triangle_count()) + " triangles");
    if (!exact) {
        HumanoidReport hr;
        if (Status s = check_humanoid(ch, mapped ? &jm : nullptr, hr); !s) return s;
    }
    rep.path = exact ? "exact" : "transfer";
    rep.vertex_count = N;

    std::vector<std::vector<float>> deltas(M, std::vector<float>(size_t(N) * 3, 0.f));  // on the character
    Surface S;  // measurement surface
    std::vector<uint8_t>& cls = out.vertex_class;
    std::vector<uint8_t> tpl_vclass(TV, (uint8_t)BodyClass::Torso);
    std::vector<uint8_t> tpl_tclass(TT);
    for (size_t t = 0; t < TT; ++t) tpl_tclass[t] = (uint8_t)body_class_of_part(model.part_names[model.part[t]]);
    // A vertex on the border of two classes takes the more distal one: hands, feet and head
    // (held still, and measured as extremities) before arms and legs, before the torso.
    auto rank = [](uint8_t c) {
        const BodyClass b = (BodyClass)c;
        return b == BodyClass::Head || b == BodyClass::Hand || b == BodyClass::Foot ? 2 : b == BodyClass::Torso ? 0 : 1;
    };
    for (size_t t = 0; t < TT; ++t)
        for (int k = 0; k < 3; ++k) {
            uint8_t& vc = tpl_vclass[model.triangles[t * 3 + k]];
            if (rank(tpl_tclass[t]) > rank(vc)) vc = tpl_tclass[t];
        }

    if (exact) {
        rep.alignment = "identity (template topology)";
        rep.measurement = "character";
        S.x = ch.positions;
        S.tri = ch.indices;
        S.region = model.region;
        cls = tpl_vclass;
        if (!model.gradients.empty()) {
            DisplacementPoisson P;
            std::vector<uint32_t> fixed;
            if (o.hold_extremities)
                for (uint32_t v = 0; v < N; ++v) {
                    const BodyClass c = (BodyClass)tpl_vclass[v];
                    if (c == BodyClass::Head || c == BodyClass::Hand || c == BodyClass::Foot) fixed.push_back(v);
                }
            if (Status s = P.init(ch.positions, ch.indices, model.anchor, fixed); !s) return Status::error(at + s.message());
            std::vector<double> g(TT * 9), u;
            for (uint32_t m = 0; m < M; ++m) {
                if (cancelled(0.1f + 0.4f * m / M, "poisson")) return Status::error(at + "cancelled");
                for (size_t i = 0; i < g.size(); ++i) g[i] = model.gradients[m][i];
                P.solve(g.data(), u);
                for (size_t i = 0; i < u.size(); ++i) deltas[m][i] = (float)u[i];
            }
            rep.notes.push_back(o.hold_extremities ? "bases from Poisson solves of G_m on the character's own triangles, hands, feet and head held still"
                                                   : "bases from Poisson solves of G_m on the character's own triangles");
        } else {
            for (uint32_t m = 0; m < M; ++m) deltas[m] = model.displacement[m];
            rep.notes.push_back("the model gives no G_m: its template fields U_m are used as they are");
        }
        S.d = deltas;
    } else {
        // Classes of the character's vertices.
        bool by_skin = mapped && classify_by_skin(ch, jm, cls);
        rep.alignment = by_skin ? "skeleton" : "shape";
        rep.measurement = "fitted template";
        // Global alignment: uniform scale by height, feet on the floor, torso centres over each other.
        float clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
        float tlo[3] = {INFINITY, INFINITY, INFINITY}, thi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t v = 0; v < N; ++v)
            for (int k = 0; k < 3; ++k) clo[k] = std::min(clo[k], ch.positions[v * 3 + k]), chi[k] = std::max(chi[k], ch.positions[v * 3 + k]);
        for (size_t v = 0; v < TV; ++v)
            for (int k = 0; k < 3; ++k) tlo[k] = std::min(tlo[k], model.vertices[v * 3 + k]), thi[k] = std::max(thi[k], model.vertices[v * 3 + k]);
        const double scale = (chi[1] - clo[1]) / std::max(1e-6f, thi[1] - tlo[1]);
        // Torso band centre (x, z) at 55-80% of the height.
        auto band_centre = [](const std::vector<float>& x, size_t n, float lo, float hi, const std::vector<uint8_t>* mask, double c[2]) {
            double sx = 0, sz = 0;
            size_t k = 0;
            for (size_t v = 0; v < n; ++v) {
                const float y = x[v * 3 + 1];
                if (y < lo || y > hi || (mask && (*mask)[v] != (uint8_t)BodyClass::Torso)) continue;
                sx += x[v * 3], sz += x[v * 3 + 2], ++k;
            }
            c[0] = k ? sx / k : 0, c[1] = k ? sz / k : 0;
        };
        double cc[2], tc[2];
        const float ch_h = chi[1] - clo[1], tp_h = thi[1] - tlo[1];
        band_centre(ch.positions, N, clo[1] + 0.55f * ch_h, clo[1] + 0.8f * ch_h, by_skin ? &cls : nullptr, cc);
        band_centre(model.vertices, TV, tlo[1] + 0.55f * tp_h, tlo[1] + 0.8f * tp_h, &tpl_vclass, tc);
        S.x.resize(TV * 3);
        for (size_t v = 0; v < TV; ++v) {
            S.x[v * 3] = (float)(cc[0] + (model.vertices[v * 3] - tc[0]) * scale);
            S.x[v * 3 + 1] = (float)(clo[1] + (model.vertices[v * 3 + 1] - tlo[1]) * scale);
            S.x[v * 3 + 2] = (float)(cc[1] + (model.vertices[v * 3 + 2] - tc[1]) * scale);
        }
        S.tri = model.triangles;
        S.region = model.region;
        S.d.assign(M, std::vector<float>(TV * 3));
        for (uint32_t m = 0; m < M; ++m)
            for (size_t i = 0; i < TV * 3; ++i) S.d[m][i] = (float)(model.displacement[m][i] * scale);
        rep.notes.push_back("template scaled by " + std::to_string(scale) + " to the character's height");

        // Shape-based classes: the nearest template part after the global alignment.
        if (!by_skin) {
            TriangleGrid all;
            all.build(&S.x, &S.tri, {});
            cls.assign(N, (uint8_t)BodyClass::Torso);
            for (uint32_t v = 0; v < N; ++v) {
                const ClosestHit h = all.closest(&ch.positions[size_t(v) * 3]);
                if (h.triangle >= 0) cls[v] = tpl_tclass[h.triangle];
            }
        }
        // Non-rigid limb fit, step 1: per-limb segment alignment (twice; shape-based classes are
        // redone against the aligned template in between).
        if (o.fit_limbs) {
            const int rounds = by_skin ? 1 : 2;
            uint32_t aligned = 0;
            std::string skipped;
            for (int round = 0; round < rounds; ++round) {
                aligned = 0, skipped.clear();
                for (int limb = 0; limb < 4; ++limb) {  // left arm, right arm, left leg, right leg
                    const bool arm = limb < 2, left = (limb % 2) == 0;
                    const uint8_t body = (uint8_t)(arm ? BodyClass::Arm : BodyClass::Leg), tip = (uint8_t)(arm ? BodyClass::Hand : BodyClass::Foot);
                    const char* lname = limb == 0 ? "left arm" : limb == 1 ? "right arm" : limb == 2 ? "left leg" : "right leg";
                    // Root -> tip segment of one limb (its arm or leg vertices with the hand or
                    // foot): the principal axis of their positions, pointing outwards and down
                    // for arms and down for legs; root and tip = centroids of the proximal and
                    // distal tenths along it. Needs no hand or foot class (an A-pose arm that the
                    // first round classified only near the shoulder still gives its direction).
                    auto segment = [&](const std::vector<float>& x, size_t n, const std::vector<uint8_t>& c, double root[3], double end[3]) {
                        double mu[3] = {0, 0, 0};
                        size_t nl = 0;
                        auto in = [&](size_t v) { return (x[v * 3] > cc[0]) == left && (c[v] == body || c[v] == tip); };
                        for (size_t v = 0; v < n; ++v)
                            if (in(v)) {
                                for (int k = 0; k < 3; ++k) mu[k] += x[v * 3 + k];
                                ++nl;
                            }
                        if (nl < 12) return false;
                        for (int k = 0; k < 3; ++k) mu[k] /= nl;
                        double C[9] = {0};
                        for (size_t v = 0; v < n; ++v)
                            if (in(v))
                                for (int i = 0; i < 3; ++i)
                                    for (int j = 0; j < 3; ++j) C[i * 3 + j] += (x[v * 3 + i] - mu[i]) * (x[v * 3 + j] - mu[j]);
                        double dir[3] = {arm ? (left ? 1.0 : -1.0) : 0.0, -1.0, 0.0};
                        for (int it = 0; it < 60; ++it) {  // power iteration
                            double q[3], len = 0;
                            for (int i = 0; i < 3; ++i) q[i] = C[i * 3] * dir[0] + C[i * 3 + 1] * dir[1] + C[i * 3 + 2] * dir[2], len += q[i] * q[i];
                            len = std::sqrt(len);
                            if (len < 1e-12) return false;
                            for (int i = 0; i < 3; ++i) dir[i] = q[i] / len;
                        }
                        const double ref[3] = {arm ? (left ? 1.0 : -1.0) : 0.0, -1.0, 0.0};
                        if (dir[0] * ref[0] + dir[1] * ref[1] + dir[2] * ref[2] < 0)
                            for (double& d : dir) d = -d;
                        double tmin = INFINITY, tmax = -INFINITY;
                        auto proj = [&](size_t v) { return (x[v * 3] - mu[0]) * dir[0] + (x[v * 3 + 1] - mu[1]) * dir[1] + (x[v * 3 + 2] - mu[2]) * dir[2]; };
                        for (size_t v = 0; v < n; ++v)
                            if (in(v)) tmin = std::min(tmin, proj(v)), tmax = std::max(tmax, proj(v));
                        double rs[3] = {0, 0, 0}, es[3] = {0, 0, 0};
                        size_t nr = 0, ne = 0;
                        for (size_t v = 0; v < n; ++v) {
                            if (!in(v)) continue;
                            const double t = proj(v);
                            if (t <= tmin + 0.1 * (tmax - tmin)) {
                                for (int k = 0; k < 3; ++k) rs[k] += x[v * 3 + k];
                                ++nr;
                            }
                            if (t >= tmax - 0.1 * (tmax - tmin)) {
                                for (int k = 0; k < 3; ++k) es[k] += x[v * 3 + k];
                                ++ne;
                            }
                        }
                        if (!nr || !ne) return false;
                        for (int k = 0; k < 3; ++k) root[k] = rs[k] / nr, end[k] = es[k] / ne;
                        return tmax - tmin > 1e-3;
                    };
                    double rt[3], et[3], rc[3], ec[3];
                    if (!segment(S.x, TV, tpl_vclass, rt, et) || !segment(ch.positions, N, cls, rc, ec)) {
                        skipped += std::string(skipped.empty() ? "" : ", ") + lname;
                        continue;
                    }
                    double ut[3], uc[3], lt = 0, lc2 = 0;
                    for (int k = 0; k < 3; ++k) ut[k] = et[k] - rt[k], uc[k] = ec[k] - rc[k], lt += ut[k] * ut[k], lc2 += uc[k] * uc[k];
                    lt = std::sqrt(lt), lc2 = std::sqrt(lc2);
                    for (int k = 0; k < 3; ++k) ut[k] /= lt, uc[k] /= lc2;
                    // Rotation taking ut to uc (Rodrigues), stretch along the axis.
                    const double ax[3] = {ut[1] * uc[2] - ut[2] * uc[1], ut[2] * uc[0] - ut[0] * uc[2], ut[0] * uc[1] - ut[1] * uc[0]};
                    const double cs = ut[0] * uc[0] + ut[1] * uc[1] + ut[2] * uc[2], sn = std::sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
                    if (cs < 0) {  // more than 90 degrees apart: classes too unreliable to turn a limb
                        skipped += std::string(skipped.empty() ? "" : ", ") + lname;
                        continue;
                    }
                    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
                    if (sn > 1e-9) {
                        const double k[3] = {ax[0] / sn, ax[1] / sn, ax[2] / sn};
                        const double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
                        double K2[9];
                        for (int i = 0; i < 3; ++i)
                            for (int j = 0; j < 3; ++j) K2[i * 3 + j] = K[i * 3] * K[j] + K[i * 3 + 1] * K[3 + j] + K[i * 3 + 2] * K[6 + j];
                        for (int i = 0; i < 9; ++i) R[i] += sn * K[i] + (1 - cs) * K2[i];
                    }
                    // Length only once the classes are final (the first shape round may see only part of a limb).
                    const double stretch = round + 1 == rounds ? std::clamp(lc2 / lt, 0.5, 2.0) : 1.0;
                    for (size_t v = 0; v < TV; ++v) {
                        if ((S.x[v * 3] > cc[0]) != left || (tpl_vclass[v] != body && tpl_vclass[v] != tip)) continue;
                        double y[3], t = 0;
                        for (int k = 0; k < 3; ++k) y[k] = S.x[v * 3 + k] - rt[k], t += y[k] * ut[k];
                        // Blend from the root (kept where it joins the torso) to the full turn.
                        const double f = std::clamp((t / lt + 0.05) / 0.3, 0.0, 1.0), w = f * f * (3 - 2 * f);
                        double q[3];
                        for (int k = 0; k < 3; ++k) q[k] = y[k] + (stretch - 1) * t * ut[k];
                        for (int i = 0; i < 3; ++i) {
                            const double full = rc[i] + R[i * 3] * q[0] + R[i * 3 + 1] * q[1] + R[i * 3 + 2] * q[2];
                            S.x[v * 3 + i] = (float)(S.x[v * 3 + i] + w * (full - S.x[v * 3 + i]));
                        }
                        for (uint32_t m = 0; m < M; ++m) {
                            float* d = &S.d[m][v * 3];
                            const double r0 = R[0] * d[0] + R[1] * d[1] + R[2] * d[2], r1 = R[3] * d[0] + R[4] * d[1] + R[5] * d[2],
                                         r2 = R[6] * d[0] + R[7] * d[1] + R[8] * d[2];
                            d[0] = (float)(d[0] + w * (r0 - d[0])), d[1] = (float)(d[1] + w * (r1 - d[1])), d[2] = (float)(d[2] + w * (r2 - d[2]));
                        }
                    }
                    ++aligned;
                }
                if (!by_skin) {  // shape-based classes against the aligned template
                    TriangleGrid all;
                    all.build(&S.x, &S.tri, {});
                    for (uint32_t v = 0; v < N; ++v) {
                        const ClosestHit h = all.closest(&ch.positions[size_t(v) * 3]);
                        if (h.triangle >= 0) cls[v] = tpl_tclass[h.triangle];
                    }
                }
            }
            rep.notes.push_back("limbs: " + itos(aligned) + " of 4 aligned to the character's segments" +
                                (skipped.empty() ? std::string() : " (not aligned: " + skipped + ")"));
        }
        if (cancelled(0.2f, "fit")) return Status::error(at + "cancelled");

        // Non-rigid fit of the template's torso: move each torso vertex to the character's torso
        // surface (closest point), smooth the offsets over the template, repeat.
        std::vector<uint32_t> ch_torso;
        for (uint32_t t = 0; t < ch.triangle_count(); ++t) {
            int n = 0;
            for (int k = 0; k < 3; ++k) n += cls[ch.indices[t * 3 + k]] == (uint8_t)BodyClass::Torso;
            if (n >= 2) ch_torso.push_back(t);
        }
        std::vector<std::vector<uint32_t>> nbr(TV);
        for (size_t t = 0; t < TT; ++t)
            for (int k = 0; k < 3; ++k) {
                const uint32_t a = S.tri[t * 3 + k], b = S.tri[t * 3 + (k + 1) % 3];
                nbr[a].push_back(b), nbr[b].push_back(a);
            }
        for (auto& n : nbr) {
            std::sort(n.begin(), n.end());
            n.erase(std::unique(n.begin(), n.end()), n.end());
        }
        std::vector<uint32_t> fit_vertices;
        for (size_t v = 0; v < TV; ++v)
            if (tpl_vclass[v] == (uint8_t)BodyClass::Torso) fit_vertices.push_back((uint32_t)v);
        const size_t torso_fit_count = fit_vertices.size();
        // Limbs join the fit, each class against the character's triangles of that class.
        std::vector<uint32_t> ch_arm, ch_leg;
        if (o.fit_limbs)
            for (uint32_t t = 0; t < ch.triangle_count(); ++t) {
                int na = 0, nl = 0;
                for (int k = 0; k < 3; ++k) na += cls[ch.indices[t * 3 + k]] == (uint8_t)BodyClass::Arm, nl += cls[ch.indices[t * 3 + k]] == (uint8_t)BodyClass::Leg;
                if (na >= 2) ch_arm.push_back(t);
                if (nl >= 2) ch_leg.push_back(t);
            }
        for (size_t v = 0; v < TV; ++v)
            if ((tpl_vclass[v] == (uint8_t)BodyClass::Arm && !ch_arm.empty()) || (tpl_vclass[v] == (uint8_t)BodyClass::Leg && !ch_leg.empty()))
                fit_vertices.push_back((uint32_t)v);
        const double max_move = 0.15 * ch_h;
        if (!ch_torso.empty() && o.fit_iterations > 0) {
            TriangleGrid g, ga, gl;
            g.build(&ch.positions, &ch.indices, ch_torso);
            if (!ch_arm.empty()) ga.build(&ch.positions, &ch.indices, ch_arm);
            if (!ch_leg.empty()) gl.build(&ch.positions, &ch.indices, ch_leg);
            auto grid_of = [&](uint32_t v) -> const TriangleGrid& {
                return tpl_vclass[v] == (uint8_t)BodyClass::Arm ? ga : tpl_vclass[v] == (uint8_t)BodyClass::Leg ? gl : g;
            };
            std::vector<float> off(TV * 3, 0.f), sm(TV * 3);
            for (uint32_t it = 0; it < o.fit_iterations; ++it) {
                std::fill(off.begin(), off.end(), 0.f);
                for (uint32_t v : fit_vertices) {
                    const ClosestHit h = grid_of(v).closest(&S.x[size_t(v) * 3]);
                    if (h.triangle < 0 || h.distance > max_move) continue;
                    for (int k = 0; k < 3; ++k) {
                        double q = 0;
                        for (int c = 0; c < 3; ++c) q += h.bary[c] * ch.positions[size_t(ch.indices[h.triangle * 3 + c]) * 3 + k];
                        off[size_t(v) * 3 + k] = (float)(q - S.x[size_t(v) * 3 + k]);
                    }
                }
                for (int pass = 0; pass < 6; ++pass) {
                    sm = off;
                    for (uint32_t v : fit_vertices) {
                        double acc[3] = {0, 0, 0};
                        for (uint32_t w : nbr[v])
                            for (int k = 0; k < 3; ++k) acc[k] += off[size_t(w) * 3 + k];
                        const double n = (double)nbr[v].size();
                        for (int k = 0; k < 3; ++k) sm[size_t(v) * 3 + k] = (float)(0.5 * off[size_t(v) * 3 + k] + 0.5 * acc[k] / n);
                    }
                    off.swap(sm);
                }
                for (uint32_t v : fit_vertices)
                    for (int k = 0; k < 3; ++k) S.x[size_t(v) * 3 + k] += off[size_t(v) * 3 + k];
                if (cancelled(0.2f + 0.2f * (it + 1) / o.fit_iterations, "fit")) return Status::error(at + "cancelled");
            }
            double ss = 0, sl = 0;
            for (size_t i = 0; i < fit_vertices.size(); ++i) {
                const uint32_t v = fit_vertices[i];
                const double d = grid_of(v).closest(&S.x[size_t(v) * 3]).distance;
                (i < torso_fit_count ? ss : sl) += d * d;
            }
            rep.fit_rms_mm = std::sqrt(ss / std::max<size_t>(1, torso_fit_count)) * 1e3;
            rep.limb_fit_rms_mm = std::sqrt(sl / std::max<size_t>(1, fit_vertices.size() - torso_fit_count)) * 1e3;
        } else {
            rep.notes.push_back("no torso fit (no torso triangles found on the character or fit disabled)");
        }

        out.fitted_template = S.x;
        // Shape-based classes again, against the fitted template (its torso now lies on the
        // character's, so arms held close to the body are told apart better).
        if (!by_skin && o.fit_iterations > 0) {
            TriangleGrid fitted;
            fitted.build(&S.x, &S.tri, {});
            for (uint32_t v = 0; v < N; ++v) {
                const ClosestHit h = fitted.closest(&ch.positions[size_t(v) * 3]);
                if (h.triangle >= 0) cls[v] = tpl_tclass[h.triangle];
            }
        }
        // Transfer: closest point on the fitted template among the parts of the vertex's class,
        // barycentric interpolation of the deltas, weight by distance (clothes follow the body).
        std::vector<std::vector<uint32_t>> by_class(kClassCount);
        for (size_t t = 0; t < TT; ++t) by_class[tpl_tclass[t]].push_back((uint32_t)t);
        std::vector<TriangleGrid> grids(kClassCount);
        for (int c = 0; c < kClassCount; ++c)
            if (!by_class[c].empty()) grids[c].build(&S.x, &S.tri, by_class[c]);
        TriangleGrid all;
        all.build(&S.x, &S.tri, {});
        const float f0 = o.transfer_full_m, f1 = std::max(o.transfer_zero_m, o.transfer_full_m + 1e-6f);
        for (uint32_t v = 0; v < N; ++v) {
            if ((v & 4095) == 0 && cancelled(0.4f + 0.3f * v / N, "transfer")) return Status::error(at + "cancelled");
            const TriangleGrid& g = grids[cls[v]].empty() ? all : grids[cls[v]];
            const ClosestHit h = g.closest(&ch.positions[size_t(v) * 3]);
            if (h.triangle < 0) continue;
            float wgt = 1.f;
            if (h.distance > f0) {
                const float t = std::min(1.f, (h.distance - f0) / (f1 - f0));
                wgt = 1.f - t * t * (3.f - 2.f * t);
            }
            if (wgt == 0.f) continue;
            for (uint32_t m = 0; m < M; ++m)
                for (int k = 0; k < 3; ++k) {
                    double d = 0;
                    for (int c = 0; c < 3; ++c) d += h.bary[c] * S.d[m][size_t(S.tri[h.triangle * 3 + c]) * 3 + k];
                    deltas[m][size_t(v) * 3 + k] = (float)(wgt * d);
                }
        }
        // Smooth the transferred deltas over the character's surface.
        if (o.smooth_iterations > 0) {
            std::vector<uint32_t> weld;
            const auto nb = welded_neighbours(ch.positions, ch.indices, weld);
            // Hands, feet and head the transfer left still stay still (the smoothing fades the
            // torso's motion out over the neck and shoulders instead of into them).
            std::vector<uint8_t> fixed(N, 0);
            for (uint32_t v = 0; v < N; ++v) {
                const BodyClass c = (BodyClass)cls[v];
                if (c != BodyClass::Head && c != BodyClass::Hand && c != BodyClass::Foot) continue;
                bool still = true;
                for (uint32_t m = 0; m < M && still; ++m)
                    for (int k = 0; k < 3; ++k) still &= deltas[m][size_t(v) * 3 + k] == 0.f;
                fixed[v] = still;
            }
            // Arms and legs may take up the torso's motion only within a few rings of it.
            {
                std::vector<int> ring(N, -1);
                std::vector<uint32_t> frontier;
                for (uint32_t v = 0; v < N; ++v) {
                    if (weld[v] != v) continue;
                    bool moving = false;
                    for (uint32_t m = 0; m < M && !moving; ++m)
                        for (int k = 0; k < 3; ++k) moving |= deltas[m][size_t(v) * 3 + k] != 0.f;
                    if (moving) ring[v] = 0, frontier.push_back(v);
                }
                for (int r = 1; r <= 3 && !frontier.empty(); ++r) {
                    std::vector<uint32_t> next;
                    for (uint32_t v : frontier)
                        for (uint32_t w : nb[v])
                            if (ring[w] < 0) ring[w] = r, next.push_back(w);
                    frontier.swap(next);
                }
                for (uint32_t v = 0; v < N; ++v) {
                    const BodyClass c = (BodyClass)cls[v];
                    if ((c == BodyClass::Arm || c == BodyClass::Leg) && ring[weld[v]] < 0) fixed[v] = 1;
                }
            }
            for (uint32_t v = 0; v < N; ++v) fixed[weld[v]] |= fixed[v];
            for (uint32_t m = 0; m < M; ++m) {
                std::vector<float>& d = deltas[m];
                std::vector<float> nd(d.size());
                for (uint32_t it = 0; it < o.smooth_iterations; ++it) {
                    for (uint32_t v = 0; v < N; ++v) {
                        const uint32_t r = weld[v];
                        const auto& n = nb[r];
                        for (int k = 0; k < 3; ++k) {
                            if (fixed[r]) {
                                nd[size_t(v) * 3 + k] = 0.f;
                                continue;
                            }
                            if (n.empty()) {
                                nd[size_t(v) * 3 + k] = d[size_t(r) * 3 + k];
                                continue;
                            }
                            double acc = 0;
                            for (uint32_t w : n) acc += d[size_t(w) * 3 + k];
                            nd[size_t(v) * 3 + k] = (float)(0.5 * d[size_t(r) * 3 + k] + 0.5 * acc / n.size());
                        }
                    }
                    d.swap(nd);
                }
                // A still vertex stays exactly still (sparsity) when the smoothing barely reaches it.
                for (float& x : d)
                    if (std::fabs(x) < 1e-7f) x = 0.f;
            }
        }
        // Measure on the character itself when its surface is closed: torso regions from the
        // fitted template's triangle nearest to each character triangle's centroid.
        if (o.measure_on_closed_character && closed_after_weld(ch.positions, ch.indices)) {
            Surface C;
            C.x = ch.positions;
            C.tri = ch.indices;
            C.region.assign(ch.triangle_count(), kRegionNone);
            bool chest = false, stomach = false;
            for (uint32_t t = 0; t < ch.triangle_count(); ++t) {
                float c[3] = {0, 0, 0};
                for (int k = 0; k < 3; ++k)
                    for (int d = 0; d < 3; ++d) c[d] += ch.positions[size_t(ch.indices[t * 3 + k]) * 3 + d] / 3.f;
                const ClosestHit h = all.closest(c);
                if (h.triangle >= 0) C.region[t] = S.region[h.triangle];
                chest |= C.region[t] == kRegionChest, stomach |= C.region[t] == kRegionStomach;
            }
            C.d = deltas;
            if (chest && stomach && triangle_mesh_volume_l(C.x, C.tri) > 0) {
                // Use it only when the transfer kept each basis's volume and chest response
                // (within a factor 2.5 of the fitted template's): a character whose torso the
                // template did not fit well is calibrated on the template instead. (2.5: the
                // closed-region chest response of the MakeHuman body's third synthetic basis is
                // 2.04 times the template's, its volume response 1.90 times; the calibration
                // then holds volume and share on the character itself.)
                std::vector<double> tv, tc, cv, cc;
                linear_response(S, tv, tc);
                linear_response(C, cv, cc);
                double scale = 0;
                for (uint32_t m = 0; m < M; ++m) scale = std::max({scale, std::fabs(tv[m]), std::fabs(tc[m])});
                bool kept = scale > 0;
                for (uint32_t m = 0; m < M && kept; ++m)
                    for (auto [a, b] : {std::pair{tv[m], cv[m]}, std::pair{tc[m], cc[m]}}) {
                        if (std::fabs(a) < 0.05 * scale && std::fabs(b) < 0.1 * scale) continue;  // negligible either way
                        if (!(a * b > 0) || std::fabs(b / a) > 2.5 || std::fabs(b / a) < 0.4) kept = false;
                    }
                if (kept) {
                    S = std::move(C);
                    rep.measurement = "character";
                } else {
                    std::string ratios;
                    char b[96];
                    for (uint32_t m = 0; m < M; ++m) {
                        std::snprintf(b, sizeof b, "%s%.2f/%.2f", m ? ", " : "", tv[m] != 0 ? cv[m] / tv[m] : 0.0, tc[m] != 0 ? cc[m] / tc[m] : 0.0);
                        ratios += b;
                    }
                    rep.notes.push_back("the character is closed but the transferred bases change its volume differently from the "
                                        "fitted template's (volume/chest response ratios per basis: " + ratios +
                                        "); calibrated on the fitted template");
                }
            }
        }
    }
    if (cancelled(0.7f, "calibrate")) return Status::error(at + "cancelled");

    // Calibration on the measurement surface.
    TorsoRef torso;
    torso_ref(S, torso);
    const double v0 = torso.v0;
    rep.rest_volume_l = v0;
    if (!(v0 > 0)) rep.notes.push_back("the measurement surface encloses no positive volume; is it closed and outward?");
    std::vector<float> tmp;
    // Linearised volume and chest response of each basis (unit weight, central differences).
    std::vector<double> gV(M), gC(M);
    for (uint32_t m = 0; m < M; ++m) {
        std::vector<double> w(M, 0.0);
        w[m] = 1e-2;
        const Measure a = measure(S, w, torso, tmp);
        w[m] = -1e-2;
        const Measure b = measure(S, w, torso, tmp);
        gV[m] = (a.dv - b.dv) / 2e-2, gC[m] = (a.chest - b.chest) / 2e-2;
    }
    double vv = 0, cv = 0;
    for (uint32_t m = 0; m < M; ++m) vv += gV[m] * gV[m], cv += gC[m] * gV[m];
    std::vector<double> dirD(M), dirV(M);
    double dn = 0;
    for (uint32_t m = 0; m < M; ++m) {
        dirD[m] = gC[m] - (vv > 0 ? cv / vv : 0) * gV[m];
        dirV[m] = vv > 0 ? gV[m] / vv : 0;
        dn += dirD[m] * dirD[m];
    }
    const bool chest_control = M >= 2 && dn > 1e-12 * std::max(1.0, vv);
    if (o.calibrate && !chest_control) rep.notes.push_back("the chest share cannot be calibrated (the bases do not separate chest and stomach)");

    RawBaked& raw = out.raw;
    raw.vertex_count = N;
    raw.s_min = model.s_min, raw.s_max = model.s_max, raw.v_min = model.v_min, raw.v_max = model.v_max;
    raw.s_knots = model.s_knots;
    if (o.calibrate) {
        // The asset covers the control range as well as the model's own table range (a learned
        // table spans only the types and volumes of its training trials, for example s in
        // [0.05, 0.95] and v in [-0.5, 0.6] L; the runtime clamps s and v to the asset's
        // range, so a narrower table would cap the volume change and the chest share).
        // Beyond the model's range the model's weights are continued (clamped in s, linear in
        // v) and the calibration sets volume and chest share there like everywhere else.
        raw.s_min = std::min(model.s_min, o.control_s_min), raw.s_max = std::max(model.s_max, o.control_s_max);
        raw.v_min = std::min(model.v_min, o.control_v_min), raw.v_max = std::max(model.v_max, o.control_v_max);
        if (raw.s_min < model.s_min || raw.s_max > model.s_max || raw.v_min < model.v_min || raw.v_max > model.v_max) {
            char b[300];
            std::snprintf(b, sizeof b,
                          "the model's table covers s in [%.2f, %.2f], v in [%.2f, %.2f] L; the asset is calibrated over s in [%.2f, %.2f], "
                          "v in [%.2f, %.2f] L (outside the model's range its weights are continued: s clamped, linear in v)",
                          model.s_min, model.s_max, model.v_min, model.v_max, raw.s_min, raw.s_max, raw.v_min, raw.v_max);
            rep.notes.push_back(b);
        }
        // Knots at least as dense as the model's, over the (possibly wider) s range.
        const double step = (model.s_max - model.s_min) / std::max(1u, model.s_knots - 1);
        raw.s_knots = std::max<uint32_t>(model.s_knots, std::min<uint32_t>(64, 1 + (uint32_t)std::ceil((raw.s_max - raw.s_min) / step - 1e-6)));
    }
    const uint32_t K = raw.s_knots;
    if (!o.calibrate) {
        raw.table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
        raw.table = model.table;
        rep.table = "cubic_s_linear_v";
        rep.notes.push_back("calibration disabled: the model's weight table is used as it is");
    } else {
        const uint32_t J = std::max(2u, o.calibration_v_knots);
        std::vector<double> vj(J);
        for (uint32_t j = 0; j < J; ++j) vj[j] = raw.v_min + (raw.v_max - raw.v_min) * j / (J - 1);
        std::vector<std::vector<double>> cal(size_t(K) * J);  // [k][j] -> weights
        double worst_newton = 0;
        // How far the model's own weights are from the calibrated ones (weak-model report):
        // the volume scale lambda the model's direction needs, and the share of the chest
        // correction in the calibrated weights.
        double lambda_lo = INFINITY, lambda_hi = 0, worst_correction = 0;
        std::vector<double> wa(M), wb(M);
        for (uint32_t k = 0; k < K; ++k) {
            const double s = raw.s_min + (raw.s_max - raw.s_min) * k / (K - 1);
            // The direction of the model's weights in v at this type, w(s, v) - w(s, 0) = v dw/dv:
            // the character is the rest shape (v = 0), so the deltas vanish there. The model's
            // intercept w(s, 0) (the mean shape of the trials of type s relative to their
            // subjects' means) is left out: a calibration scaling the full w(s, v) would have a
            // pole where the intercept's volume cancels v dw/dv, with weights of hundreds and
            // metre-sized deltas that cancel only on the measurement surface.
            model_view_weights(model, s, model.v_min, wa.data());
            model_view_weights(model, s, model.v_max, wb.data());
            std::vector<double> slope(M);
            for (uint32_t m = 0; m < M; ++m) slope[m] = (wb[m] - wa[m]) / (model.v_max - model.v_min);
            for (uint32_t j = 0; j < J; ++j) {
                std::vector<double> w0(M);
                for (uint32_t m = 0; m < M; ++m) w0[m] = vj[j] * slope[m];
                double e = 0;
                cal[size_t(k) * J + j] = calibrate_point(S, w0, dirV, dirD, s, vj[j], torso, chest_control, tmp, &e);
                worst_newton = std::max(worst_newton, e);
                if (std::fabs(vj[j]) >= 0.5) {
                    double gv0 = 0, n0 = 0, nc = 0, lam = 0;
                    for (uint32_t m = 0; m < M; ++m) gv0 += gV[m] * w0[m];
                    lam = std::fabs(gv0) > 1e-12 ? vj[j] / gv0 : INFINITY;
                    lambda_lo = std::min(lambda_lo, lam), lambda_hi = std::max(lambda_hi, lam);
                    const std::vector<double>& wc = cal[size_t(k) * J + j];
                    for (uint32_t m = 0; m < M; ++m) {
                        const double base = std::isfinite(lam) ? lam * w0[m] : 0.0;
                        n0 += base * base, nc += (wc[m] - base) * (wc[m] - base);
                    }
                    worst_correction = std::max(worst_correction, std::sqrt(nc / std::max(n0 + nc, 1e-300)));
                }
            }
            if (cancelled(0.7f + 0.15f * (k + 1) / K, "calibrate")) return Status::error(at + "cancelled");
        }
        if (worst_newton > 1e-3) rep.notes.push_back("calibration did not converge everywhere (residual " + std::to_string(worst_newton) + " L)");
        rep.calibration_scale_min = std::isfinite(lambda_lo) ? lambda_lo : 0;
        rep.calibration_scale_max = std::isfinite(lambda_hi) ? lambda_hi : 0;
        rep.calibration_correction = worst_correction;
        if (!(lambda_lo > 0.5 && lambda_hi < 2.0)) {
            char b[300];
            std::snprintf(b, sizeof b,
                          exact ? "WEAK MODEL: on this character the model's weights give between %.3g and %.3g times the asked volume change "
                                  "(calibration scales them by %.3g..%.3g); check the model's training report"
                                : "calibration: the transferred bases with the model's weights give between %.3g and %.3g times the asked "
                                  "volume change (scaled by %.3g..%.3g): the transfer changed their volume response, or the model is weak",
                          lambda_hi > 0 ? 1 / lambda_hi : 0.0, lambda_lo > 0 ? 1 / lambda_lo : 0.0, lambda_lo, lambda_hi);
            rep.notes.push_back(b);
        }
        if (worst_correction > 0.5) {
            char b[300];
            std::snprintf(b, sizeof b,
                          exact ? "WEAK MODEL: up to %.0f%% of the calibrated weights are the chest-share correction rather than the model's own "
                                  "breathing type (its types are poorly separated; more subjects or trials help)"
                                : "calibration: up to %.0f%% of the calibrated weights are the chest-share correction rather than the model's own "
                                  "breathing type (the transfer changed the bases' chest response, or the model's types are poorly separated)",
                          worst_correction * 100);
            rep.notes.push_back(b);
        }
        // Linear-in-v fit per s knot (least squares over the v grid), then its volume error.
        std::vector<float> lin(size_t(K) * M * 2);
        double mv = 0;
        for (double v : vj) mv += v / J;
        double sxx = 0;
        for (double v : vj) sxx += (v - mv) * (v - mv);
        double lin_err = 0;
        for (uint32_t k = 0; k < K; ++k) {
            const double s = raw.s_min + (raw.s_max - raw.s_min) * k / (K - 1);
            for (uint32_t m = 0; m < M; ++m) {
                double mw = 0, sxy = 0;
                for (uint32_t j = 0; j < J; ++j) mw += cal[size_t(k) * J + j][m] / J;
                for (uint32_t j = 0; j < J; ++j) sxy += (vj[j] - mv) * (cal[size_t(k) * J + j][m] - mw);
                const double slope = sxy / sxx, icpt = mw - slope * mv;
                lin[(size_t(k) * M + m) * 2] = (float)icpt, lin[(size_t(k) * M + m) * 2 + 1] = (float)slope;
            }
            for (uint32_t j = 0; j < J; ++j) {
                std::vector<double> w(M);
                for (uint32_t m = 0; m < M; ++m) w[m] = lin[(size_t(k) * M + m) * 2] + vj[j] * lin[(size_t(k) * M + m) * 2 + 1];
                const Measure r = measure(S, w, torso, tmp);
                lin_err = std::max(lin_err, std::fabs(r.dv - vj[j]) / std::max(std::fabs(vj[j]), 0.5));
                (void)s;
            }
        }
        const bool bicubic = o.table == TableChoice::Bicubic || (o.table == TableChoice::Auto && lin_err > o.linear_table_tolerance);
        if (bicubic) {
            raw.table_kind = PN_TABLE_BICUBIC;
            raw.v_knots = J;
            raw.table.resize(size_t(K) * J * M);
            for (uint32_t k = 0; k < K; ++k)
                for (uint32_t j = 0; j < J; ++j)
                    for (uint32_t m = 0; m < M; ++m) raw.table[(size_t(k) * J + j) * M + m] = (float)cal[size_t(k) * J + j][m];
            rep.table = "bicubic";
            char b[200];
            std::snprintf(b, sizeof b, "a linear-in-v table would miss the volume by %.2f%%: bicubic table with %u v knots (pn_collapse fits a line over v)",
                          lin_err * 100, J);
            rep.notes.push_back(b);
        } else {
            raw.table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
            raw.table = lin;
            rep.table = "cubic_s_linear_v";
        }
    }

    if (yaw) {
        for (auto& d : deltas) yaw_rotate(d, 4 - yaw);
        if (!out.fitted_template.empty()) yaw_rotate(out.fitted_template, 4 - yaw);
    }
    // Normal deltas: finite difference of the area-weighted normals on the character.
    if (o.normals) {
        raw.normal_bases.assign(M, std::vector<float>(size_t(N) * 3, 0.f));
        std::vector<float> n0(size_t(N) * 3), n1(size_t(N) * 3), p(size_t(N) * 3);
        detail::compute_normals(ch0.positions, ch0.indices, 0, N, n0);
        for (uint32_t m = 0; m < M; ++m) {
            for (size_t i = 0; i < p.size(); ++i) p[i] = ch0.positions[i] + deltas[m][i];
            detail::compute_normals(p, ch.indices, 0, N, n1);
            for (size_t i = 0; i < p.size(); ++i) raw.normal_bases[m][i] = n1[i] - n0[i];
        }
        // Vertices the bases do not move keep zero normal deltas exactly.
        for (uint32_t v = 0; v < N; ++v) {
            bool moves = false;
            for (uint32_t m = 0; m < M && !moves; ++m)
                for (int k = 0; k < 3; ++k) moves |= deltas[m][size_t(v) * 3 + k] != 0.f;
            if (!moves)
                for (uint32_t m = 0; m < M; ++m)
                    for (int k = 0; k < 3; ++k) raw.normal_bases[m][size_t(v) * 3 + k] = 0.f;
        }
    }
    raw.bases = deltas;

    // Pose onto the character's joints.
    if (o.pose && mapped && !model.pose.empty()) {
        const detail::Mat3 Rf = ch.frame.rotation;
        std::map<std::string, RawPoseJoint> joints;
        std::vector<std::string> order;
        for (const RawPoseJoint& pj : model.pose) {
            CanonicalJoint cj;
            canonical_joint_from_name(pj.name, &cj);
            const int node = jm.node[(int)cj];
            if (node < 0) {
                rep.notes.push_back("pose joint '" + pj.name + "' has no joint on the character; skipped");
                continue;
            }
            const std::string& nm = ch.nodes[node].name;
            if (nm.empty() || nm.size() >= PN_JOINT_NAME_SIZE) {
                rep.notes.push_back("pose joint '" + pj.name + "': node name empty or longer than 47 bytes; skipped");
                continue;
            }
            detail::Mat3 Rw = detail::linear_part(ch.nodes[node].world);
            for (int c = 0; c < 3; ++c) {  // remove scale
                const double l = std::sqrt(Rw[c * 3] * Rw[c * 3] + Rw[c * 3 + 1] * Rw[c * 3 + 1] + Rw[c * 3 + 2] * Rw[c * 3 + 2]);
                if (l > 0)
                    for (int r = 0; r < 3; ++r) Rw[c * 3 + r] /= l;
            }
            // world (normalised) -> file frame -> joint local: r_local = Rw^T Rf^T r.
            const detail::Mat3 A = detail::mul(detail::transpose(Rw), detail::transpose(Rf));
            if (!joints.count(nm)) {
                RawPoseJoint j;
                j.name = nm;
                joints[nm] = j;
                order.push_back(nm);
            }
            for (int g = 0; g < 2; ++g)
                for (int c = 0; c < 2; ++c) {
                    const detail::Vec3 r{pj.coef[g][c][0], pj.coef[g][c][1], pj.coef[g][c][2]};
                    const detail::Vec3 l = detail::mul(A, r);
                    for (int k = 0; k < 3; ++k) joints[nm].coef[g][c][k] += (float)l[k];
                }
        }
        for (const std::string& n : order) raw.joints.push_back(joints[n]);
    } else if (o.pose && !model.pose.empty()) {
        rep.notes.push_back("no breathing pose: the character has no mapped skin");
    }
    rep.pose_joints = (uint32_t)raw.joints.size();
    raw.rest_volume_l = (float)v0;
    {
        nlohmann::ordered_json meta;
        meta["character"] = ch.source;
        meta["units"] = {{"length", "m"}, {"volume", "L"}};
        meta["provenance"] = model.provenance;
        meta["model"] = model.name;
        meta["bake"] = {{"path", rep.path}, {"alignment", rep.alignment}, {"measurement", rep.measurement}, {"table", rep.table},
                        {"calibrated", o.calibrate}, {"sparsity_tolerance_m", o.sparsity_tolerance_m},
                        {"quantization_tolerance_m", o.quantization_tolerance_m}};
        meta["vertex_order"] = "flattened character order (docs/characters.md)";
        raw.metadata_json = meta.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
    if (cancelled(0.9f, "write")) return Status::error(at + "cancelled");

    BakeWriteOptions wo;
    wo.storage = PN_STORAGE_INT16;
    wo.sparsity_tolerance_m = o.sparsity_tolerance_m;
    BakeWriteStats st;
    if (Status s = write_baked(raw, wo, out.pnb, &st); !s) return Status::error(at + s.message());
    if (st.max_quantization_error_m > o.quantization_tolerance_m) {
        wo.storage = PN_STORAGE_FLOAT32;
        rep.notes.push_back("int16 storage would exceed the quantization tolerance; float32 used");
        if (Status s = write_baked(raw, wo, out.pnb, &st); !s) return Status::error(at + s.message());
    }
    rep.storage = wo.storage;
    rep.affected_count = st.affected_count;
    rep.basis_count = M;
    rep.max_quantization_error_m = st.max_quantization_error_m;
    rep.lod_error_mm = st.drop_error_mm;
    out.basis_order = st.basis_order;

    // Fidelity numbers from the written asset (the runtime's own evaluation).
    AlignedBytes img(out.pnb.data(), out.pnb.size());
    pn_baked b;
    if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK)
        return Status::error(at + "the written asset does not load: " + pn_result_message(r));
    std::vector<float> w(M + 1), pos(size_t(N) * 3);
    const float ss[] = {0.f, 0.25f, 0.5f, 0.75f, 1.f};
    const float vs[] = {-1.f, -0.5f, 0.5f, 1.f, 2.f, 3.f};
    std::vector<uint32_t> cweld;
    const std::vector<std::vector<uint32_t>> cnb = welded_neighbours(ch.positions, ch.indices, cweld);
    for (float s : ss)
        for (float v : vs) {
            if (v < raw.v_min || v > raw.v_max) continue;
            pn_weights(&b, s, v, w.data(), M + 1);
            pn_eval_job job{};
            job.baked = &b, job.weights = w.data(), job.k = M, job.out = pos.data(), job.out_stride = 12, job.out_count = N;
            pn_evaluate(&job);  // deltas only
            // Volume and chest share on the measurement surface.
            Measure r;
            if (exact) {
                std::vector<float> x = ch.positions;
                for (size_t i = 0; i < x.size(); ++i) x[i] += pos[i];
                r = measure_positions(x, S, torso);
            } else {
                std::vector<double> wd(M);  // model order
                for (uint32_t i = 0; i < M; ++i) wd[st.basis_order[i]] = w[i];
                r = measure(S, wd, torso, tmp);
            }
            rep.max_volume_error = std::max(rep.max_volume_error, std::fabs(r.dv - v) / std::max(std::fabs((double)v), 0.5));
            if (std::fabs(v) >= 0.5f && std::fabs(r.torso) > 1e-9)
                rep.max_chest_share_error = std::max(rep.max_chest_share_error, std::fabs(r.share - s));
            for (uint32_t i = 0; i < N; ++i) {
                const BodyClass c = (BodyClass)cls[i];
                const double d = std::sqrt((double)pos[i * 3] * pos[i * 3] + (double)pos[i * 3 + 1] * pos[i * 3 + 1] + (double)pos[i * 3 + 2] * pos[i * 3 + 2]);
                if (c == BodyClass::Hand || c == BodyClass::Foot || c == BodyClass::Head)
                    rep.max_extremity_motion_mm = std::max(rep.max_extremity_motion_mm, d * 1e3);
                if (v == raw.v_max || v == 3.f) {
                    rep.max_displacement_mm = std::max(rep.max_displacement_mm, d * 1e3);
                    if (cweld[i] != i || cnb[i].empty()) continue;
                    double mean[3] = {0, 0, 0};
                    for (uint32_t j : cnb[i])
                        for (int k = 0; k < 3; ++k) mean[k] += pos[size_t(j) * 3 + k];
                    double e = 0;
                    for (int k = 0; k < 3; ++k) {
                        const double q = pos[size_t(i) * 3 + k] - mean[k] / cnb[i].size();
                        e += q * q;
                    }
                    rep.max_roughness_mm = std::max(rep.max_roughness_mm, std::sqrt(e) * 1e3);
                }
            }
        }
    for (float s : ss) rep.collapse_error_mm = std::max(rep.collapse_error_mm, baked_collapse_error_mm(b, s));
    out.measure_vertices = S.x;
    out.measure_triangles = S.tri;
    out.measure_region = S.region;
    out.measure_deltas = S.d;
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    progress.report(1.f, "done");
    return {};
}

// ---- Files ---------------------------------------------------------------------------------

Status load_breath_csv(const std::string& path, std::vector<BreathSample>& out) {
    out.clear();
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes, uint64_t(256) << 20); !s) return s;
    std::string text((const char*)bytes.data(), bytes.size());
    std::istringstream is(text);
    std::string line;
    size_t ln = 0;
    while (std::getline(is, line)) {
        ++ln;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        BreathSample b;
        char extra;
        if (std::sscanf(line.c_str(), "%f,%f,%f %c", &b.time_s, &b.s, &b.v, &extra) != 3) {
            if (out.empty() && ln == 1 && std::isalpha((unsigned char)line[0])) continue;  // header
            return Status::error(path + ":" + std::to_string(ln) + ": expected 'time_s,s,v'");
        }
        if (!std::isfinite(b.time_s) || !std::isfinite(b.s) || !std::isfinite(b.v))
            return Status::error(path + ":" + std::to_string(ln) + ": not a finite number");
        if (!out.empty() && !(b.time_s > out.back().time_s))
            return Status::error(path + ":" + std::to_string(ln) + ": time must increase");
        out.push_back(b);
    }
    if (out.empty()) return Status::error(path + ": no samples");
    return {};
}

Status bake_to_files(const BreathingModelView& model, const std::string& character_path, const ImportOptions& import_options,
                     const BakeOptions& options, const BakeOutputs& outputs, const Progress& progress, BakeResult& out) {
    if (outputs.pnb.empty()) return Status::error("bake: no output .pnb path");
    Character c;
    if (Status s = import_character(character_path, import_options, c); !s) return s;
    if (Status s = bake_character(model, c, options, progress, out); !s) return s;
    std::vector<uint8_t> gltf;
    if (!outputs.gltf.empty()) {
        AlignedBytes img(out.pnb.data(), out.pnb.size());
        pn_baked b;
        if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK) return Status::error(std::string("bake: ") + pn_result_message(r));
        MorphTargetOptions mo = outputs.morph;
        if (mo.mode == MorphMode::Collapsed && out.raw.table_kind != PN_TABLE_CUBIC_S_LINEAR_V) {
            char note[200];
            std::snprintf(note, sizeof note, "collapsed morph targets at s = %.2f: least-squares line over v, max error %.3f mm", mo.s,
                          baked_collapse_error_mm(b, mo.s));
            out.report.notes.push_back(note);
        }
        MorphTargets mt;
        if (Status s = morph_targets_from_baked(b, c.vertex_count(), mo, mt); !s) return Status::error(outputs.gltf + ": " + s.message());
        MorphAnimation an;
        GltfScene scene;
        scene.character = &c;
        scene.targets = &mt;
        if (!outputs.clip.empty()) {
            if (Status s = breathing_animation(b, mo, outputs.clip, an); !s) return Status::error(outputs.gltf + ": " + s.message());
            scene.animation = &an;
        }
        GltfExportOptions go = outputs.gltf_options;
        const bool glb = outputs.gltf.size() >= 4 && outputs.gltf.substr(outputs.gltf.size() - 4) == ".glb";
        go.binary = glb;
        if (Status s = write_character_gltf(scene, go, gltf, &out.report.notes); !s) return Status::error(outputs.gltf + ": " + s.message());
    }
    // Heat maps at maximum inhale from the written asset, on one colour scale.
    std::vector<float> chest_d, stomach_d;
    float smin = 0, smax = 1, vmin = -1, vmax = 3;
    if (!outputs.heatmap_prefix.empty()) {
        AlignedBytes img(out.pnb.data(), out.pnb.size());
        pn_baked b;
        if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK) return Status::error(std::string("bake: ") + pn_result_message(r));
        const uint32_t M = pn_baked_basis_count(&b), N = c.vertex_count();
        pn_baked_ranges(&b, &smin, &smax, &vmin, &vmax);
        std::vector<float> w(M + 1);
        float mx = 0;
        for (auto [s, d] : {std::pair<float, std::vector<float>*>{smax, &chest_d}, {smin, &stomach_d}}) {
            pn_weights(&b, s, vmax, w.data(), M + 1);
            d->assign(size_t(N) * 3, 0.f);
            pn_eval_job job{};
            job.baked = &b, job.weights = w.data(), job.k = M, job.out = d->data(), job.out_stride = 12, job.out_count = N;
            pn_evaluate(&job);
            for (size_t i = 0; i + 2 < d->size(); i += 3)
                mx = std::max(mx, std::sqrt((*d)[i] * (*d)[i] + (*d)[i + 1] * (*d)[i + 1] + (*d)[i + 2] * (*d)[i + 2]) * 1e3f);
        }
        out.report.heatmap_v_l = vmax;
        out.report.heatmap_max_mm = mx;
    }
    // Everything is in memory: write the outputs, each atomically.
    if (Status s = write_file_atomic(outputs.pnb, out.pnb); !s) return s;
    if (!outputs.gltf.empty())
        if (Status s = write_file_atomic(outputs.gltf, gltf); !s) return s;
    if (!outputs.report_json.empty())
        if (Status s = write_file_atomic(outputs.report_json, out.report.json()); !s) return s;
    if (!outputs.report_text.empty())
        if (Status s = write_file_atomic(outputs.report_text, out.report.text()); !s) return s;
    if (!outputs.heatmap_prefix.empty()) {
        const float mx = (float)out.report.heatmap_max_mm;
        const std::string name = std::filesystem::path(character_path).filename().string();
        char title[256];
        std::snprintf(title, sizeof title, "%s: chest breathing (s = %.2f), maximum inhale v = %.2f L", name.c_str(), smax, vmax);
        if (Status s = write_heatmap_png(outputs.heatmap_prefix + "_chest.png", c, chest_d, mx, title); !s) return s;
        std::snprintf(title, sizeof title, "%s: stomach breathing (s = %.2f), maximum inhale v = %.2f L", name.c_str(), smin, vmax);
        if (Status s = write_heatmap_png(outputs.heatmap_prefix + "_stomach.png", c, stomach_d, mx, title); !s) return s;
    }
    return {};
}

// ---- Heat maps and collapse error -----------------------------------------------------------

Image heatmap_image(const Character& c, const std::vector<float>& delta, float max_mm, const std::string& title, int height,
                    BodyViewsLayout* layout) {
    const uint32_t N = c.vertex_count();
    double ground = INFINITY;
    for (uint32_t v = 0; v < N; ++v) ground = std::min(ground, (double)c.positions[size_t(v) * 3 + 1]);
    if (!std::isfinite(ground)) ground = 0;
    // The wider view (across the shoulders) goes first as "front": a character whose facing the
    // import left along X is turned by -90 degrees about Y (x' = -z, z' = x).
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < N; ++v)
        for (int k = 0; k < 3; k += 2) lo[k] = std::min(lo[k], (double)c.positions[size_t(v) * 3 + k]), hi[k] = std::max(hi[k], (double)c.positions[size_t(v) * 3 + k]);
    const bool turn = N > 0 && hi[2] - lo[2] > hi[0] - lo[0];
    auto place = [&](double x, double y, double z) { return turn ? Vec3{-z, y - ground, x} : Vec3{x, y - ground, z}; };
    std::vector<Vec3> rest(N), moved(N);
    for (uint32_t v = 0; v < N; ++v) {
        const float* p = &c.positions[size_t(v) * 3];
        const float* d = &delta[size_t(v) * 3];
        rest[v] = place(p[0], p[1], p[2]);
        moved[v] = place(p[0] + (double)d[0], p[1] + (double)d[1], p[2] + (double)d[2]);
    }
    std::vector<Triangle> tris(c.indices.size() / 3);
    for (size_t t = 0; t < tris.size(); ++t) tris[t] = {c.indices[t * 3], c.indices[t * 3 + 1], c.indices[t * 3 + 2]};
    BodyPicture pic;
    pic.title = title;
    pic.positions = moved;
    pic.triangles = tris;
    pic.reference = rest;
    pic.max_mm = max_mm;
    pic.height_px = height;
    pic.legend_title = "displacement";
    if (layout) *layout = body_views_layout(pic);
    return render_body_views(pic);
}

Status write_heatmap_png(const std::string& path, const Character& c, const std::vector<float>& delta, float max_mm,
                         const std::string& title, int height) {
    if (delta.size() != size_t(c.vertex_count()) * 3) return Status::error(path + ": heat map: one delta per vertex expected");
    if (height < 240 || height > 4096) return Status::error(path + ": heat map: height must be 240 .. 4096 pixels");
    if (c.vertex_count() == 0) return Status::error(path + ": heat map: the character has no vertices");
    return write_png(path, heatmap_image(c, delta, max_mm, title, height));
}

double baked_collapse_error_mm(const pn_baked& b, float s, uint32_t v_samples) {
    const uint32_t M = pn_baked_basis_count(&b), A = pn_baked_affected_count(&b);
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&b, &smin, &smax, &vmin, &vmax);
    std::vector<float> ca(size_t(A) * 3 + 3), cb(ca.size()), d(ca.size()), w(M + 1);
    if (pn_collapse(&b, s, M, ca.data(), cb.data(), A + 1) != PN_OK) return INFINITY;
    double worst = 0;
    for (uint32_t i = 0; i < std::max(2u, v_samples); ++i) {
        const float v = vmin + (vmax - vmin) * i / (std::max(2u, v_samples) - 1);
        pn_weights(&b, s, v, w.data(), M + 1);
        pn_evaluate_sparse(&b, w.data(), M, 0, d.data(), 12, A + 1);
        for (uint32_t x = 0; x < A; ++x) {
            double e2 = 0;
            for (int k = 0; k < 3; ++k) {
                const double e = (double)d[x * 3 + k] - ((double)ca[x * 3 + k] + (double)v * cb[x * 3 + k]);
                e2 += e * e;
            }
            worst = std::max(worst, std::sqrt(e2));
        }
    }
    return worst * 1e3;
}

}  // namespace pneuma::baker
