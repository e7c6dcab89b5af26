// Body classes (torso, head, arm, hand, leg, foot) of the template and of the character, the
// skeleton mapping, and the choice between the exact and the transfer path.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <unordered_map>

#include "closest_point.hpp"
#include "context.hpp"

namespace pneuma::baker {

namespace {

bool contains(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

}  // namespace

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

// Breathing moves the torso, neck and shoulders (paper sec. 3.1; PHYSIOLOGY.md). The Poisson
// solves hold still the head, the hands and forearms, the feet, and the legs below the crotch,
// so a chest that grows taller or wider neither lifts the head nor stretches the legs; the
// neck, the upper arms and the hips (above the crotch) between them and the torso absorb the
// motion smoothly. (Holding the whole leg class puts a kink where the belly meets the front of
// the thigh, which reaches above the crotch.)
std::vector<uint8_t> held_template_vertices(const std::vector<float>& x, const std::vector<uint32_t>& tri, const std::vector<uint8_t>& part,
                                            const std::vector<std::string>& part_names) {
    const size_t V = x.size() / 3, T = tri.size() / 3;
    std::vector<uint8_t> tclass(T), torso_only(V, 1);
    for (size_t t = 0; t < T; ++t) {
        tclass[t] = (uint8_t)body_class_of_part(part_names[part[t]]);
        if ((BodyClass)tclass[t] != BodyClass::Torso)
            for (int k = 0; k < 3; ++k) torso_only[tri[t * 3 + k]] = 0;
    }
    double crotch = INFINITY;  // the lowest vertex of the torso alone
    for (size_t v = 0; v < V; ++v)
        if (torso_only[v]) crotch = std::min(crotch, (double)x[v * 3 + 1]);
    std::vector<uint8_t> held(V, 0);
    for (size_t t = 0; t < T; ++t) {
        const BodyClass c = (BodyClass)tclass[t];
        std::string n = part_names[part[t]];
        for (char& ch : n) ch = (char)std::tolower((unsigned char)ch);
        const bool forearm = c == BodyClass::Arm && (contains(n, "forearm") || contains(n, "lower_arm") || contains(n, "lowerarm"));
        const bool all = c == BodyClass::Head || c == BodyClass::Hand || c == BodyClass::Foot || forearm;
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = tri[t * 3 + k];
            if (all || (c == BodyClass::Leg && x[v * 3 + 1] < crotch)) held[v] = 1;
        }
    }
    return held;
}

namespace bake {

namespace {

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

}  // namespace

std::vector<double> distance_to_torso(const std::vector<float>& x, const std::vector<uint8_t>& cls, double limit) {
    const size_t n = cls.size();
    std::vector<double> out(n, limit);
    std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
    auto key = [&](const float* p, int dx, int dy, int dz) {
        const int64_t a = (int64_t)std::floor(p[0] / limit) + dx, b = (int64_t)std::floor(p[1] / limit) + dy, c = (int64_t)std::floor(p[2] / limit) + dz;
        return (uint64_t)(a * 73856093) ^ (uint64_t)(b * 19349663) ^ (uint64_t)(c * 83492791);
    };
    for (uint32_t v = 0; v < n; ++v)
        if ((BodyClass)cls[v] == BodyClass::Torso) grid[key(&x[size_t(v) * 3], 0, 0, 0)].push_back(v), out[v] = 0;
    for (uint32_t v = 0; v < n; ++v) {
        if (out[v] == 0) continue;
        const float* p = &x[size_t(v) * 3];
        double best = limit * limit;
        for (int i = -1; i <= 1; ++i)
            for (int j = -1; j <= 1; ++j)
                for (int k = -1; k <= 1; ++k) {
                    auto it = grid.find(key(p, i, j, k));
                    if (it == grid.end()) continue;
                    for (uint32_t w : it->second) {
                        const float* q = &x[size_t(w) * 3];
                        best = std::min(best, (double)(p[0] - q[0]) * (p[0] - q[0]) + (double)(p[1] - q[1]) * (p[1] - q[1]) + (double)(p[2] - q[2]) * (p[2] - q[2]));
                    }
                }
        out[v] = std::sqrt(best);
    }
    return out;
}

bool is_held_class(uint8_t c) {
    const BodyClass b = (BodyClass)c;
    return b == BodyClass::Head || b == BodyClass::Hand || b == BodyClass::Foot || b == BodyClass::Leg;
}

Status classify_template(Context& cx) {
    const BreathingModelView& m = cx.model;
    cx.tpl_tclass.resize(cx.TT);
    for (size_t t = 0; t < cx.TT; ++t) cx.tpl_tclass[t] = (uint8_t)body_class_of_part(m.part_names[m.part[t]]);
    // A vertex on the border of two classes takes the more distal one: hands, feet and head
    // before arms and legs, before the torso.
    auto rank = [](uint8_t c) {
        const BodyClass b = (BodyClass)c;
        return b == BodyClass::Head || b == BodyClass::Hand || b == BodyClass::Foot ? 2 : b == BodyClass::Torso ? 0 : 1;
    };
    cx.tpl_vclass.assign(cx.TV, (uint8_t)BodyClass::Torso);
    for (size_t t = 0; t < cx.TT; ++t)
        for (int k = 0; k < 3; ++k) {
            uint8_t& vc = cx.tpl_vclass[m.triangles[t * 3 + k]];
            if (rank(cx.tpl_tclass[t]) > rank(vc)) vc = cx.tpl_tclass[t];
        }
    cx.tpl_held.assign(cx.TV, 0);
    if (cx.o.hold_extremities) cx.tpl_held = held_template_vertices(m.vertices, m.triangles, m.part, m.part_names);
    return {};
}

Status map_skeleton(Context& cx) {
    const Character& ch = cx.ch;
    BakeReport& rep = cx.out.report;
    UserJointMap user;
    if (!cx.o.joint_map_path.empty())
        if (Status s = load_user_joint_map(cx.o.joint_map_path, user); !s) return s;
    cx.mapped = cx.o.use_skeleton && !ch.skins.empty() && (bool)map_joints(ch, cx.o.joint_map_path.empty() ? nullptr : &user, cx.jm);
    rep.joint_convention = ch.skins.empty() ? "no skin" : cx.jm.convention;
    if (!ch.frame.axes_reason.empty()) rep.notes.push_back("axes: " + ch.frame.axes_reason);
    if (!ch.frame.scale_reason.empty()) rep.notes.push_back("units: " + ch.frame.scale_reason);
    if (!ch.skins.empty() && !cx.mapped) rep.notes.push_back("skeleton not used: " + cx.jm.report);

    const bool same_topology = cx.N == cx.TV && ch.indices == cx.model.triangles;
    cx.exact = cx.o.path == BakePath::Exact || (cx.o.path == BakePath::Auto && same_topology);
    if (cx.exact && !same_topology)
        return Status::error(cx.at + "the exact path needs the template's topology (" + std::to_string(cx.TV) + " vertices, " +
                             std::to_string(cx.TT) + " triangles in the template's order); the character has " + std::to_string(cx.N) +
                             " vertices, " + std::to_string(ch.triangle_count()) + " triangles");
    if (!cx.exact) {
        HumanoidReport hr;
        if (Status s = check_humanoid(ch, cx.mapped ? &cx.jm : nullptr, hr); !s) return s;
    }
    rep.path = cx.exact ? "exact" : "transfer";
    rep.vertex_count = cx.N;
    return {};
}

Status classify_character(Context& cx) {
    std::vector<uint8_t>& cls = cx.out.vertex_class;
    if (cx.exact) {
        cls = cx.tpl_vclass;
        cx.out.report.alignment = "identity (template topology)";
        return {};
    }
    cx.by_skin = cx.mapped && classify_by_skin(cx.ch, cx.jm, cls);
    cx.out.report.alignment = cx.by_skin ? "skeleton" : "shape";
    if (!cx.by_skin) cls.assign(cx.N, (uint8_t)BodyClass::Torso);  // set from the template after the alignment
    return {};
}

void classes_from_template(Context& cx, const std::vector<float>& tpl_x) {
    detail::TriangleGrid all;
    all.build(&tpl_x, &cx.model.triangles, {});
    std::vector<uint8_t>& cls = cx.out.vertex_class;
    cls.assign(cx.N, (uint8_t)BodyClass::Torso);
    for (uint32_t v = 0; v < cx.N; ++v) {
        const detail::ClosestHit h = all.closest(&cx.ch.positions[size_t(v) * 3]);
        if (h.triangle >= 0) cls[v] = cx.tpl_tclass[h.triangle];
    }
    // Above the placed template's chin, near the midline, everything is head: the inside of a
    // mouth or the underside of a jaw can lie nearer the template's neck than its face.
    double chin = INFINITY, lo = INFINITY, hi = -INFINITY, mid = 0;
    size_t nh = 0;
    for (size_t v = 0; v < cx.TV; ++v) {
        lo = std::min(lo, (double)tpl_x[v * 3 + 1]), hi = std::max(hi, (double)tpl_x[v * 3 + 1]);
        if ((BodyClass)cx.tpl_vclass[v] != BodyClass::Head) continue;
        chin = std::min(chin, (double)tpl_x[v * 3 + 1]), mid += tpl_x[v * 3], ++nh;
    }
    if (!nh) return;
    mid /= (double)nh;
    const double half = 0.08 * (hi - lo);
    for (uint32_t v = 0; v < cx.N; ++v)
        if (cx.ch.positions[size_t(v) * 3 + 1] > chin && std::fabs(cx.ch.positions[size_t(v) * 3] - mid) < half) cls[v] = (uint8_t)BodyClass::Head;
}

}  // namespace bake
}  // namespace pneuma::baker
