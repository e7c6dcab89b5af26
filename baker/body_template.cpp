// The default body template and the rigging rules shared with user meshes.
//
// Parts: every triangle goes to the body segment whose bone is nearest after normalising the
// distance by the segment's typical radius (a limb is "near" at 1 radius, the torso at its
// elliptical cross-section); limb chains are then cut by planes at the elbow, wrist, knee and
// ankle (normal = bisector of the adjacent bones), and the torso by heights taken from the
// landmarks: pelvis below halfway between hip joints and navel (+2 cm), abdomen up to halfway
// between the 10th rib and the xiphoid, chest above; the clavicle parts are the torso's top
// outside the neck above the armpits. This is the SCAPE 19-part layout.
//
// Breathing regions: the torso (chest, abdomen, pelvis and clavicle parts) is split by a
// horizontal plane into an upper "chest" and a lower "stomach" region of equal capped volume
// (paper sec. 3.1: "an upper and lower segment of roughly equal volume"); the split height is
// found by bisection. Volumes close each region's openings with centroid fans (mesh.hpp).
//
// Skin weights: one-hot by part (with the torso parts refined by spine-joint heights), then
// 16 rounds of Laplacian smoothing over the mesh (so weights never bleed across gaps such as
// the armpit), keeping the 4 largest.
#include "pneuma/baker/body_template.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "pneuma/baker/io.hpp"

#include "implicit_body.hpp"
#include "remesh.hpp"

namespace pneuma::baker {

namespace {

constexpr const char* kJointNames[JOINT_COUNT] = {
    "hips", "spine", "spine1", "spine2", "chest", "neck", "head",
    "l_clavicle", "l_shoulder", "l_elbow", "l_wrist",
    "r_clavicle", "r_shoulder", "r_elbow", "r_wrist",
    "l_hip", "l_knee", "l_ankle", "l_toe",
    "r_hip", "r_knee", "r_ankle", "r_toe"};
constexpr int kJointParents[JOINT_COUNT] = {
    -1, J_HIPS, J_SPINE, J_SPINE1, J_SPINE2, J_CHEST, J_NECK,
    J_CHEST, J_L_CLAVICLE, J_L_SHOULDER, J_L_ELBOW,
    J_CHEST, J_R_CLAVICLE, J_R_SHOULDER, J_R_ELBOW,
    J_HIPS, J_L_HIP, J_L_KNEE, J_L_ANKLE,
    J_HIPS, J_R_HIP, J_R_KNEE, J_R_ANKLE};
constexpr const char* kPartNames[PART_COUNT] = {
    "head", "neck", "chest", "abdomen", "pelvis", "l_clavicle", "r_clavicle", "l_upper_arm", "r_upper_arm",
    "l_forearm", "r_forearm", "l_hand", "r_hand", "l_thigh", "r_thigh", "l_shin", "r_shin", "l_foot", "r_foot"};

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b, double* t_out = nullptr) {
    const Vec3 ab = b - a;
    const double l2 = dot(ab, ab);
    double t = l2 > 0 ? dot(p - a, ab) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    if (t_out) *t_out = t;
    return length(p - (a + ab * t));
}

// Half width / half depth of the torso at a height, from the vertices inside the shoulders.
struct TorsoProfile {
    double y0 = 0, dy = 0.02;
    std::vector<double> half_width, half_depth, center_z;
    void build(const RiggedBody& b) {
        const double top = b.joints[J_NECK].y, bottom = b.landmarks.crotch_y;
        const double xlim = 0.85 * std::fabs(b.joints[J_L_SHOULDER].x);
        y0 = bottom;
        const int n = std::max(2, int((top - bottom) / dy) + 1);
        half_width.assign(n, 0);
        std::vector<double> zlo(n, 1e9), zhi(n, -1e9);
        for (const Vec3& p : b.mesh.positions) {
            if (p.y < bottom || p.y > top || std::fabs(p.x) > xlim) continue;
            const int i = std::clamp(int((p.y - bottom) / dy + 0.5), 0, n - 1);
            half_width[i] = std::max(half_width[i], std::fabs(p.x));
            zlo[i] = std::min(zlo[i], p.z);
            zhi[i] = std::max(zhi[i], p.z);
        }
        half_depth.assign(n, 0.1);
        center_z.assign(n, 0);
        for (int i = 0; i < n; ++i) {
            if (zhi[i] > zlo[i]) {
                half_depth[i] = 0.5 * (zhi[i] - zlo[i]);
                center_z[i] = 0.5 * (zhi[i] + zlo[i]);
            }
            if (half_width[i] <= 0) half_width[i] = 0.12;
        }
    }
    void at(double y, double& a, double& b, double& zc) const {
        const double f = std::clamp((y - y0) / dy, 0.0, double(half_width.size() - 1));
        const int i = std::min(int(f), int(half_width.size()) - 2);
        const double t = f - i;
        a = half_width[i] * (1 - t) + half_width[i + 1] * t;
        b = half_depth[i] * (1 - t) + half_depth[i + 1] * t;
        zc = center_z[i] * (1 - t) + center_z[i + 1] * t;
    }
};

enum Chain { C_TORSO, C_HEAD, C_NECK, C_L_ARM, C_R_ARM, C_L_LEG, C_R_LEG };

int classify(const RiggedBody& b, const TorsoProfile& torso, const Vec3& p) {
    const auto& J = b.joints;
    const BodyLandmarks& L = b.landmarks;
    const double s = L.stature / 1.75;
    // Torso: elliptical normalised distance to the vertical axis between crotch and neck.
    double a, d, zc;
    torso.at(p.y, a, d, zc);
    const double ex = std::sqrt((p.x / a) * (p.x / a) + ((p.z - zc) / d) * ((p.z - zc) / d));
    const double ey = std::max(0.0, L.crotch_y - p.y) / (0.03 * s) + std::max(0.0, p.y - J[J_NECK].y) / (0.04 * s);
    double best = std::sqrt(ex * ex + ey * ey);
    int chain = C_TORSO;
    auto consider = [&](int c, double dist, double radius) {
        if (dist / radius < best) {
            best = dist / radius;
            chain = c;
        }
    };
    const Vec3 head_top{J[J_HEAD].x, L.stature, J[J_HEAD].z};
    consider(C_HEAD, segment_distance(p, J[J_HEAD] + Vec3{0, 0.03 * s, 0}, head_top - Vec3{0, 0.07 * s, 0}), 0.085 * s);
    consider(C_NECK, segment_distance(p, J[J_NECK], J[J_HEAD]), 0.058 * s);
    for (int side = 0; side < 2; ++side) {
        const int o = side ? J_R_CLAVICLE - J_L_CLAVICLE : 0;
        const Vec3 tip = side ? L.r_hand_tip : L.l_hand_tip;
        double arm = segment_distance(p, J[J_L_SHOULDER + o], J[J_L_ELBOW + o]) / (0.046 * s);
        arm = std::min(arm, segment_distance(p, J[J_L_ELBOW + o], J[J_L_WRIST + o]) / (0.036 * s));
        arm = std::min(arm, segment_distance(p, J[J_L_WRIST + o], tip) / (0.034 * s));
        consider(side ? C_R_ARM : C_L_ARM, arm, 1.0);
        const int lo = side ? J_R_HIP - J_L_HIP : 0;
        const Vec3 toe = side ? L.r_toe_tip : L.l_toe_tip, heel = side ? L.r_heel : L.l_heel;
        double leg = segment_distance(p, J[J_L_HIP + lo], J[J_L_KNEE + lo]) / (0.082 * s);
        leg = std::min(leg, segment_distance(p, J[J_L_KNEE + lo], J[J_L_ANKLE + lo]) / (0.052 * s));
        leg = std::min(leg, segment_distance(p, J[J_L_ANKLE + lo], toe) / (0.045 * s));
        leg = std::min(leg, segment_distance(p, heel + Vec3{0, 0.03 * s, 0}, toe) / (0.045 * s));
        consider(side ? C_R_LEG : C_L_LEG, leg, 1.0);
    }
    return chain;
}

bool beyond(const Vec3& p, const Vec3& joint, const Vec3& before, const Vec3& after) {
    const Vec3 n = normalize(normalize(joint - before) + normalize(after - joint));
    return dot(p - joint, n) > 0;
}

int part_of(const RiggedBody& b, const TorsoProfile& torso, const Vec3& p) {
    const auto& J = b.joints;
    const BodyLandmarks& L = b.landmarks;
    const double s = L.stature / 1.75;
    switch (classify(b, torso, p)) {
        case C_HEAD: return P_HEAD;
        case C_NECK: return P_NECK;
        case C_L_ARM:
        case C_R_ARM: {
            const bool right = p.x < 0;
            const int o = right ? J_R_CLAVICLE - J_L_CLAVICLE : 0;
            const Vec3 tip = right ? L.r_hand_tip : L.l_hand_tip;
            if (beyond(p, J[J_L_WRIST + o], J[J_L_ELBOW + o], tip)) return right ? P_R_HAND : P_L_HAND;
            if (beyond(p, J[J_L_ELBOW + o], J[J_L_SHOULDER + o], J[J_L_WRIST + o])) return right ? P_R_FOREARM : P_L_FOREARM;
            return right ? P_R_UPPER_ARM : P_L_UPPER_ARM;
        }
        case C_L_LEG:
        case C_R_LEG: {
            const bool right = p.x < 0;
            const int o = right ? J_R_HIP - J_L_HIP : 0;
            if (p.y < J[J_L_ANKLE + o].y + 0.012 * s) return right ? P_R_FOOT : P_L_FOOT;
            if (beyond(p, J[J_L_KNEE + o], J[J_L_HIP + o], J[J_L_ANKLE + o])) return right ? P_R_SHIN : P_L_SHIN;
            return right ? P_R_THIGH : P_L_THIGH;
        }
        default: break;
    }
    const double armpit_y = 0.5 * (J[J_L_SHOULDER].y + J[J_R_SHOULDER].y) - 0.065 * s;
    if (p.y > armpit_y && std::fabs(p.x) > 0.065 * s) return p.x > 0 ? P_L_CLAVICLE : P_R_CLAVICLE;
    if (p.y > J[J_NECK].y - 0.01 * s) return P_NECK;
    const double pelvis_top = 0.5 * (J[J_L_HIP].y + L.navel_y) + 0.02 * s;
    const double abdomen_top = 0.5 * (L.rib10_y + L.xiphoid_y);
    if (p.y < pelvis_top) return P_PELVIS;
    if (p.y < abdomen_top) return P_ABDOMEN;
    return P_CHEST;
}

int influence_joint(const RiggedBody& b, int part, const Vec3& p) {
    const auto& J = b.joints;
    const double pelvis_top = 0.5 * (J[J_L_HIP].y + b.landmarks.navel_y) + 0.02 * b.landmarks.stature / 1.75;
    switch (part) {
        case P_HEAD: return J_HEAD;
        case P_NECK: return J_NECK;
        case P_CHEST:
        case P_ABDOMEN:
        case P_PELVIS:
            // The spine joints take the torso in height bands between them.
            if (p.y < pelvis_top) return J_HIPS;
            if (p.y < J[J_SPINE1].y) return J_SPINE;
            if (p.y < J[J_SPINE2].y) return J_SPINE1;
            if (p.y < J[J_CHEST].y) return J_SPINE2;
            return J_CHEST;
        case P_L_CLAVICLE: return J_L_CLAVICLE;
        case P_R_CLAVICLE: return J_R_CLAVICLE;
        case P_L_UPPER_ARM: return J_L_SHOULDER;
        case P_R_UPPER_ARM: return J_R_SHOULDER;
        case P_L_FOREARM: return J_L_ELBOW;
        case P_R_FOREARM: return J_R_ELBOW;
        case P_L_HAND: return J_L_WRIST;
        case P_R_HAND: return J_R_WRIST;
        case P_L_THIGH: return J_L_HIP;
        case P_R_THIGH: return J_R_HIP;
        case P_L_SHIN: return J_L_KNEE;
        case P_R_SHIN: return J_R_KNEE;
        case P_L_FOOT: return p.z > J[J_L_TOE].z ? J_L_TOE : J_L_ANKLE;
        case P_R_FOOT: return p.z > J[J_R_TOE].z ? J_R_TOE : J_R_ANKLE;
        default: return J_HIPS;
    }
}

// Keeps each part one edge-connected patch: smaller islands join the part that borders them most.
void clean_part_islands(std::span<const Triangle> tris, std::vector<uint8_t>& part) {
    const size_t nf = tris.size();
    struct E {
        uint32_t a, b, f;
        bool operator<(const E& o) const { return a != o.a ? a < o.a : (b != o.b ? b < o.b : f < o.f); }
    };
    std::vector<E> es;
    for (uint32_t f = 0; f < nf; ++f)
        for (int i = 0; i < 3; ++i) es.push_back({std::min(tris[f][i], tris[f][(i + 1) % 3]), std::max(tris[f][i], tris[f][(i + 1) % 3]), f});
    std::sort(es.begin(), es.end());
    std::vector<std::array<uint32_t, 3>> nb(nf, {UINT32_MAX, UINT32_MAX, UINT32_MAX});
    std::vector<uint8_t> count(nf, 0);
    for (size_t i = 0; i + 1 < es.size(); ++i)
        if (es[i].a == es[i + 1].a && es[i].b == es[i + 1].b) {
            if (count[es[i].f] < 3) nb[es[i].f][count[es[i].f]++] = es[i + 1].f;
            if (count[es[i + 1].f] < 3) nb[es[i + 1].f][count[es[i + 1].f]++] = es[i].f;
        }
    for (int round = 0; round < 6; ++round) {
        std::vector<int> comp(nf, -1);
        std::vector<size_t> comp_size;
        std::vector<uint8_t> comp_part;
        for (uint32_t f = 0; f < nf; ++f) {
            if (comp[f] >= 0) continue;
            const int c = (int)comp_size.size();
            std::vector<uint32_t> stack{f};
            comp[f] = c;
            size_t n = 0;
            while (!stack.empty()) {
                const uint32_t g = stack.back();
                stack.pop_back();
                ++n;
                for (uint32_t h : nb[g])
                    if (h != UINT32_MAX && comp[h] < 0 && part[h] == part[f]) {
                        comp[h] = c;
                        stack.push_back(h);
                    }
            }
            comp_size.push_back(n);
            comp_part.push_back(part[f]);
        }
        std::vector<size_t> largest(PART_COUNT, 0);
        std::vector<int> largest_comp(PART_COUNT, -1);
        for (size_t c = 0; c < comp_size.size(); ++c)
            if (comp_size[c] > largest[comp_part[c]]) {
                largest[comp_part[c]] = comp_size[c];
                largest_comp[comp_part[c]] = (int)c;
            }
        bool changed = false;
        std::vector<std::array<uint32_t, PART_COUNT>> border(comp_size.size());
        for (auto& b : border) b.fill(0);
        for (uint32_t f = 0; f < nf; ++f)
            for (uint32_t h : nb[f])
                if (h != UINT32_MAX && comp[h] != comp[f]) ++border[comp[f]][part[h]];
        for (uint32_t f = 0; f < nf; ++f) {
            const int c = comp[f];
            if (c == largest_comp[part[f]]) continue;
            const auto& b = border[c];
            const uint8_t to = (uint8_t)(std::max_element(b.begin(), b.end()) - b.begin());
            if (b[to] > 0) {
                part[f] = to;
                changed = true;
            }
        }
        if (!changed) break;
    }
}

bool is_torso_part(int part) {
    return part == P_CHEST || part == P_ABDOMEN || part == P_PELVIS || part == P_L_CLAVICLE || part == P_R_CLAVICLE;
}

std::array<CappedRegion, 2> split_torso(const RiggedBody& body, double split_y) {
    std::vector<uint32_t> upper, lower;
    const auto& P = body.mesh.positions;
    for (uint32_t f = 0; f < body.mesh.triangles.size(); ++f) {
        if (!is_torso_part(body.face_part[f])) continue;
        const Triangle& t = body.mesh.triangles[f];
        const double cy = (P[t[0]].y + P[t[1]].y + P[t[2]].y) / 3.0;
        (cy > split_y ? upper : lower).push_back(f);
    }
    return {make_capped_region(body.mesh.triangles, std::move(upper)), make_capped_region(body.mesh.triangles, std::move(lower))};
}

}  // namespace

const char* joint_name(int joint) { return joint >= 0 && joint < JOINT_COUNT ? kJointNames[joint] : "?"; }
int joint_parent(int joint) { return joint >= 0 && joint < JOINT_COUNT ? kJointParents[joint] : -1; }
const char* part_name(int part) { return part >= 0 && part < PART_COUNT ? kPartNames[part] : "?"; }
const char* region_name(int region) {
    return region == R_CHEST ? "chest" : (region == R_STOMACH ? "stomach" : "none");
}

std::array<float, JOINT_COUNT> dense_weights(const SkinWeights& skin, uint32_t v) {
    std::array<float, JOINT_COUNT> w{};
    for (int k = 0; k < SkinWeights::kMax; ++k) w[skin.joints[v][k]] += skin.weights[v][k];
    return w;
}

std::array<CappedRegion, 2> breathing_regions(const RiggedBody& body) {
    std::vector<uint32_t> chest, stomach;
    for (uint32_t f = 0; f < body.face_region.size(); ++f) {
        if (body.face_region[f] == R_CHEST) chest.push_back(f);
        else if (body.face_region[f] == R_STOMACH) stomach.push_back(f);
    }
    return {make_capped_region(body.mesh.triangles, std::move(chest)), make_capped_region(body.mesh.triangles, std::move(stomach))};
}

Status rig_body(RiggedBody& body) {
    TriMesh& m = body.mesh;
    if (m.positions.empty() || m.triangles.empty()) return Status::error(body.name + ": empty mesh");
    if (body.landmarks.stature <= 0) return Status::error(body.name + ": landmarks.stature is not set");
    TorsoProfile torso;
    torso.build(body);
    const size_t nf = m.triangles.size(), nv = m.positions.size();
    body.face_part.assign(nf, P_CHEST);
    for (size_t f = 0; f < nf; ++f) {
        const Triangle& t = m.triangles[f];
        body.face_part[f] = (uint8_t)part_of(body, torso, (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0);
    }
    clean_part_islands(m.triangles, body.face_part);
    // Vertex part: majority of incident faces (ties to the lowest id), for skin weights.
    std::vector<std::array<uint16_t, PART_COUNT>> votes(nv);
    for (auto& v : votes) v.fill(0);
    for (size_t f = 0; f < nf; ++f)
        for (uint32_t v : m.triangles[f]) ++votes[v][body.face_part[f]];
    std::vector<std::array<float, JOINT_COUNT>> w(nv);
    for (size_t v = 0; v < nv; ++v) {
        w[v].fill(0);
        const int part = int(std::max_element(votes[v].begin(), votes[v].end()) - votes[v].begin());
        w[v][influence_joint(body, part, m.positions[v])] = 1;
    }
    const Adjacency adj = vertex_adjacency(nv, m.triangles);
    std::vector<std::array<float, JOINT_COUNT>> next(nv);
    for (int it = 0; it < 16; ++it) {
        for (size_t v = 0; v < nv; ++v) {
            const auto nb = adj.of((uint32_t)v);
            std::array<float, JOINT_COUNT> acc{};
            for (uint32_t u : nb)
                for (int j = 0; j < JOINT_COUNT; ++j) acc[j] += w[u][j];
            const float inv = nb.empty() ? 0.f : 0.5f / float(nb.size());
            for (int j = 0; j < JOINT_COUNT; ++j) next[v][j] = (nb.empty() ? 1.f : 0.5f) * w[v][j] + inv * acc[j];
        }
        w.swap(next);
    }
    body.skin.joints.assign(nv, {});
    body.skin.weights.assign(nv, {});
    for (size_t v = 0; v < nv; ++v) {
        std::array<int, JOINT_COUNT> order;
        for (int j = 0; j < JOINT_COUNT; ++j) order[j] = j;
        std::partial_sort(order.begin(), order.begin() + SkinWeights::kMax, order.end(),
                          [&](int a, int b) { return w[v][a] > w[v][b] || (w[v][a] == w[v][b] && a < b); });
        float sum = 0;
        for (int k = 0; k < SkinWeights::kMax; ++k) sum += w[v][order[k]];
        for (int k = 0; k < SkinWeights::kMax; ++k) {
            body.skin.joints[v][k] = (uint8_t)order[k];
            body.skin.weights[v][k] = sum > 0 ? w[v][order[k]] / sum : (k == 0 ? 1.f : 0.f);
        }
    }
    // Chest / stomach split of equal capped volume.
    double lo = body.landmarks.navel_y - 0.1 * body.landmarks.stature, hi = body.landmarks.sternal_notch_y;
    for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        const auto r = split_torso(body, mid);
        const double vu = capped_region_volume(r[0], m.positions, m.triangles);
        const double vl = capped_region_volume(r[1], m.positions, m.triangles);
        (vu > vl ? lo : hi) = mid;
    }
    body.split_y = 0.5 * (lo + hi);
    body.face_region.assign(nf, R_NONE);
    const auto r = split_torso(body, body.split_y);
    for (uint32_t f : r[0].faces) body.face_region[f] = R_CHEST;
    for (uint32_t f : r[1].faces) body.face_region[f] = R_STOMACH;
    return {};
}

RiggedBody build_default_template(const TemplateOptions& options) {
    detail::ImplicitBody implicit;
    const detail::ScalarField field = [&](const Vec3& p) { return implicit.value(p); };
    RiggedBody body;
    body.mesh = detail::marching_tetrahedra(field, implicit.box_lo(), implicit.box_hi(), options.grid_cell_m);
    detail::RemeshOptions ro;
    ro.target_vertices = options.target_vertices;
    ro.sizing = [&](const Vec3& p) { return implicit.sizing(p); };
    detail::isotropic_remesh(body.mesh, field, ro);
    // Feet exactly on y = 0.
    double min_y = 1e9;
    for (const Vec3& p : body.mesh.positions) min_y = std::min(min_y, p.y);
    for (Vec3& p : body.mesh.positions) p.y -= min_y;
    body.joints = implicit.joints();
    body.landmarks = implicit.landmarks();
    for (Vec3& j : body.joints) j.y -= min_y;
    double max_y = 0;
    for (const Vec3& p : body.mesh.positions) max_y = std::max(max_y, p.y);
    body.landmarks.stature = max_y;
    rig_body(body);
    return body;
}

namespace {

// Template cache file: "PNTC", version, then the arrays of a RiggedBody in native
// little-endian order. Bump kCacheVersion whenever the template or its rig changes.
constexpr uint32_t kCacheVersion = 1;

template <class T>
void put(std::vector<uint8_t>& b, const T& v) {
    const uint8_t* p = (const uint8_t*)&v;
    b.insert(b.end(), p, p + sizeof(T));
}
template <class T>
void put_vec(std::vector<uint8_t>& b, const std::vector<T>& v) {
    put(b, (uint64_t)v.size());
    const uint8_t* p = (const uint8_t*)v.data();
    b.insert(b.end(), p, p + v.size() * sizeof(T));
}
struct Reader {
    const uint8_t* p;
    size_t n, at = 0;
    bool ok = true;
    template <class T>
    void get(T& v) {
        if (at + sizeof(T) > n) { ok = false; return; }
        std::memcpy(&v, p + at, sizeof(T));
        at += sizeof(T);
    }
    template <class T>
    void get_vec(std::vector<T>& v) {
        uint64_t c = 0;
        get(c);
        if (!ok || c > (n - at) / sizeof(T)) { ok = false; return; }
        v.resize(c);
        std::memcpy(v.data(), p + at, c * sizeof(T));
        at += c * sizeof(T);
    }
};

std::vector<uint8_t> encode_template(const RiggedBody& b) {
    std::vector<uint8_t> out;
    put(out, uint32_t(0x43544e50));  // "PNTC"
    put(out, kCacheVersion);
    put_vec(out, b.mesh.positions);
    put_vec(out, b.mesh.triangles);
    put(out, b.joints);
    put(out, b.landmarks);
    put_vec(out, b.skin.joints);
    put_vec(out, b.skin.weights);
    put_vec(out, b.face_part);
    put_vec(out, b.face_region);
    put(out, b.split_y);
    return out;
}

bool decode_template(const AlignedBytes& bytes, RiggedBody& b) {
    Reader r{bytes.data(), bytes.size()};
    uint32_t magic = 0, version = 0;
    r.get(magic);
    r.get(version);
    if (!r.ok || magic != 0x43544e50 || version != kCacheVersion) return false;
    r.get_vec(b.mesh.positions);
    r.get_vec(b.mesh.triangles);
    r.get(b.joints);
    r.get(b.landmarks);
    r.get_vec(b.skin.joints);
    r.get_vec(b.skin.weights);
    r.get_vec(b.face_part);
    r.get_vec(b.face_region);
    r.get(b.split_y);
    const size_t nv = b.mesh.positions.size(), nf = b.mesh.triangles.size();
    if (!r.ok || r.at != bytes.size() || b.skin.joints.size() != nv || b.skin.weights.size() != nv ||
        b.face_part.size() != nf || b.face_region.size() != nf)
        return false;
    for (const Triangle& t : b.mesh.triangles)
        for (uint32_t v : t)
            if (v >= nv) return false;
    return true;
}

}  // namespace

const RiggedBody& default_template() {
    static std::once_flag once;
    static RiggedBody body;
    std::call_once(once, [] {
        const char* cache = std::getenv("PNEUMA_TEMPLATE_CACHE");
        if (cache && *cache) {
            AlignedBytes bytes;
            if (read_file(cache, bytes, uint64_t(64) << 20).ok() && decode_template(bytes, body)) return;
            body = build_default_template();
            write_file_atomic(cache, encode_template(body));  // best effort: a failed write only costs time
            return;
        }
        body = build_default_template();
    });
    return body;
}

}  // namespace pneuma::baker
