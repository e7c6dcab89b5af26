// The shape space: scaled-skeleton skinning of the template (see shape_space.hpp).
//
// Numbers and their sources (../shared/ANTHROPOMETRY.md):
// - Female vs male skeleton at equal stature, ANSUR II (Gordon et al. 2014, calc): biacromial
//   0.224 H vs 0.237 H (clavicles 6% shorter), hip breadth 0.217 H vs 0.197 H (pelvis 8-10%
//   wider), neck circumference 330 vs 398 mm at 1629 vs 1756 mm stature (11% thinner neck
//   relative to H), waist/hip ratio 0.842 vs 0.921.
// - Fat distribution: men gain girth mostly at the waist (android), women at hips and thighs
//   (gynoid): NHANES waist +2.7 cm vs hip +1.7 cm per BMI unit in men, +2.4 / +1.9 in women
//   (sec. 2 fits for BMI 18-35); the per-segment factors below follow those slopes.
// - Proportion terms are scaled so +-1 moves a ratio to stature by about 2 SD (ANSUR II SDs of
//   height ratios are 0.007-0.015 H; biacromial SD 19 mm, hip breadth SD 24 mm).
#include "pneuma/baker/shape_space.hpp"

#include <algorithm>
#include <cmath>

#include "mat3.hpp"

namespace pneuma::baker {

namespace {

using detail::Mat3;

bool is_torso_joint(int j) { return j <= J_CHEST; }

// The direction of joint j's bone (towards the part it carries).
Vec3 bone_direction(const RiggedBody& b, int j) {
    const auto& J = b.joints;
    const auto& L = b.landmarks;
    switch (j) {
        case J_HIPS: return normalize(J[J_SPINE] - J[J_HIPS]);
        case J_SPINE: return normalize(J[J_SPINE1] - J[J_SPINE]);
        case J_SPINE1: return normalize(J[J_SPINE2] - J[J_SPINE1]);
        case J_SPINE2: return normalize(J[J_CHEST] - J[J_SPINE2]);
        case J_CHEST: return normalize(J[J_NECK] - J[J_CHEST]);
        case J_NECK: return normalize(J[J_HEAD] - J[J_NECK]);
        case J_HEAD: return {0, 1, 0};
        case J_L_WRIST: return normalize(L.l_hand_tip - J[J_L_WRIST]);
        case J_R_WRIST: return normalize(L.r_hand_tip - J[J_R_WRIST]);
        case J_L_TOE: return normalize(L.l_toe_tip - J[J_L_TOE]);
        case J_R_TOE: return normalize(L.r_toe_tip - J[J_R_TOE]);
        default: break;
    }
    for (int c = 0; c < JOINT_COUNT; ++c)
        if (joint_parent(c) == j) return normalize(J[c] - J[j]);
    return {0, 1, 0};
}

// Per-joint factors: length along the bone, girth across it (x and the third axis for the
// torso; the same for limbs).
struct JointScale {
    double length = 1, gx = 1, gz = 1;
};

// Relative fat gain per unit of girth, per joint (the part the joint carries), male / female.
constexpr double kFatMale[JOINT_COUNT] = {
    1.00, 1.35, 1.20, 0.85, 0.55, 0.45, 0.04,  // hips spine spine1 spine2 chest neck head
    0.45, 0.80, 0.50, 0.10,                    // l clavicle shoulder elbow wrist
    0.45, 0.80, 0.50, 0.10,                    // r
    0.80, 0.50, 0.15, 0.05,                    // l hip knee ankle toe
    0.80, 0.50, 0.15, 0.05};
constexpr double kFatFemale[JOINT_COUNT] = {
    1.25, 1.05, 0.90, 0.75, 0.55, 0.40, 0.04,
    0.45, 0.90, 0.55, 0.10,
    0.45, 0.90, 0.55, 0.10,
    1.10, 0.60, 0.15, 0.05,
    1.10, 0.60, 0.15, 0.05};
// Girth gain per unit of muscularity.
constexpr double kMuscle[JOINT_COUNT] = {
    0.02, -0.04, -0.03, 0.02, 0.07, 0.08, 0.0,
    0.10, 0.10, 0.07, 0.02,
    0.10, 0.10, 0.07, 0.02,
    0.07, 0.06, 0.01, 0.0,
    0.07, 0.06, 0.01, 0.0};

std::array<JointScale, JOINT_COUNT> joint_scales(const ShapeParams& s, double girth) {
    std::array<JointScale, JOINT_COUNT> js{};
    const bool f = s.sex == BodySex::female;
    const double m = std::clamp(s.muscularity, -1.0, 1.0);
    for (int j = 0; j < JOINT_COUNT; ++j) {
        const double fat = (f ? kFatFemale : kFatMale)[j];
        const double g = std::max(0.3, 1.0 + girth * fat + m * kMuscle[j]);
        js[j].gx = js[j].gz = g;
    }
    // The trunk gains more in depth than in breadth: ANSUR II slopes per BMI unit relative to
    // the mean (hip breadth 1.3% vs buttock depth 2.4% in men, 1.6 / 2.5% in women; waist
    // 2.25 / 3.1%, 2.5 / 3.5%; chest 1.0 / 2.2%, 1.2 / 2.5%), normalised to buttock depth.
    constexpr double kx_m[5] = {0.54, 0.94, 0.90, 0.65, 0.42}, kz_m[5] = {1.00, 1.29, 1.22, 1.10, 0.92};
    constexpr double kx_f[5] = {0.67, 1.04, 0.98, 0.75, 0.50}, kz_f[5] = {1.04, 1.46, 1.38, 1.25, 1.04};
    // The template's trunk is about 10% broader than ANSUR II means at equal volume (its
    // breadths were set for BMI 24 with a flatter trunk): narrow it here, depth takes the rest.
    constexpr double kBreadth[5] = {0.89, 0.93, 0.92, 0.91, 0.90};
    for (int j = J_HIPS; j <= J_CHEST; ++j) {
        const double mus = m * kMuscle[j];
        js[j].gx = kBreadth[j] * std::max(0.3, 1.0 + girth * (f ? kx_f : kx_m)[j] + mus);
        js[j].gz = std::max(0.3, 1.0 + girth * (f ? kz_f : kz_m)[j] + mus);
    }
    // Sex differences of the skeleton and soft tissue at equal stature (ANSUR II ratios).
    if (f) {
        for (int j : {J_L_CLAVICLE, J_R_CLAVICLE}) js[j].length *= 0.93;
        js[J_HIPS].gx *= 1.09;
        js[J_SPINE].gx *= 0.97;
        js[J_SPINE1].gx *= 0.93;
        js[J_SPINE2].gx *= 0.94;
        js[J_CHEST].gx *= 0.95;
        js[J_CHEST].gz *= 0.96;
        js[J_NECK].gx *= 0.88;
        js[J_NECK].gz *= 0.88;
        for (int j : {J_L_SHOULDER, J_R_SHOULDER, J_L_ELBOW, J_R_ELBOW}) js[j].gx = js[j].gz = js[j].gx * 0.92;
        for (int j : {J_L_WRIST, J_R_WRIST, J_L_ANKLE, J_R_ANKLE, J_L_TOE, J_R_TOE}) js[j].gx = js[j].gz = js[j].gx * 0.93;
        js[J_HEAD].gx *= 0.96;
        js[J_HEAD].gz *= 0.96;
    }
    // Proportion terms (+-1 = about 2 SD of the ratio to stature).
    const double legs = 1.0 + 0.04 * std::clamp(s.leg_length, -1.0, 1.0);
    for (int j : {J_L_HIP, J_R_HIP, J_L_KNEE, J_R_KNEE}) js[j].length *= legs;
    const double arms = 1.0 + 0.05 * std::clamp(s.arm_length, -1.0, 1.0);
    for (int j : {J_L_SHOULDER, J_R_SHOULDER, J_L_ELBOW, J_R_ELBOW}) js[j].length *= arms;
    const double shoulders = 1.0 + 0.12 * std::clamp(s.shoulder_width, -1.0, 1.0);
    for (int j : {J_L_CLAVICLE, J_R_CLAVICLE}) js[j].length *= shoulders;
    js[J_HIPS].gx *= 1.0 + 0.07 * std::clamp(s.hip_width, -1.0, 1.0);
    return js;
}

struct Affine {
    Mat3 m;
    Vec3 from, to;  // p -> to + m (p - from)
    Vec3 apply(const Vec3& p) const { return to + m * (p - from); }
};

// The template-only data make_body needs, computed once per template.
struct TemplateFrame {
    std::array<Vec3, JOINT_COUNT> dir{};
    std::vector<double> bust_weight;  // per vertex, 0..1, for the female bust
    std::array<uint32_t, 2> bust_vertex{};
    double torso_axis_z = 0;  // middle of the trunk's depth at the navel
    // Vertices whose heights are the y-landmarks after shaping.
    uint32_t v_crotch = 0, v_navel = 0, v_rib10 = 0, v_xiphoid = 0, v_nipple = 0, v_notch = 0, v_chin = 0;
    uint32_t v_hand[2]{}, v_toe[2]{}, v_heel[2]{};
};

uint32_t nearest_vertex(const std::vector<Vec3>& P, const Vec3& q, double zbias = 0) {
    uint32_t best = 0;
    double bd = 1e30;
    for (uint32_t i = 0; i < P.size(); ++i) {
        const Vec3 d = P[i] - q;
        const double v = dot(d, d) - zbias * P[i].z;
        if (v < bd) {
            bd = v;
            best = i;
        }
    }
    return best;
}

// Frontmost vertex on the midline (|x| small) near height y.
uint32_t midline_front(const std::vector<Vec3>& P, double y) {
    uint32_t best = 0;
    double bz = -1e30;
    for (uint32_t i = 0; i < P.size(); ++i)
        if (std::fabs(P[i].x) < 0.02 && std::fabs(P[i].y - y) < 0.012 && P[i].z > bz) {
            bz = P[i].z;
            best = i;
        }
    return bz > -1e29 ? best : nearest_vertex(P, {0, y, 0.3});
}

TemplateFrame make_frame(const RiggedBody& b) {
    TemplateFrame t;
    for (int j = 0; j < JOINT_COUNT; ++j) t.dir[j] = bone_direction(b, j);
    const auto& P = b.mesh.positions;
    const auto& L = b.landmarks;
    t.v_navel = midline_front(P, L.navel_y);
    t.v_rib10 = midline_front(P, L.rib10_y);
    {
        double back = 1e30;
        for (const Vec3& p : P)
            if (std::fabs(p.x) < 0.02 && std::fabs(p.y - L.navel_y) < 0.012) back = std::min(back, p.z);
        t.torso_axis_z = back < 1e29 ? 0.5 * (back + P[t.v_navel].z) : 0.0;
    }
    t.v_xiphoid = midline_front(P, L.xiphoid_y);
    t.v_notch = midline_front(P, L.sternal_notch_y);
    t.v_chin = midline_front(P, L.chin_y);
    {
        uint32_t best = 0;
        double by = 1e30;
        for (uint32_t i = 0; i < P.size(); ++i)
            if (std::fabs(P[i].x) < 0.015 && P[i].y > 0.3 * L.stature && P[i].y < 0.6 * L.stature && P[i].y < by &&
                std::fabs(P[i].z) < 0.1) {
                by = P[i].y;
                best = i;
            }
        t.v_crotch = best;
    }
    t.v_hand[0] = nearest_vertex(P, L.l_hand_tip);
    t.v_hand[1] = nearest_vertex(P, L.r_hand_tip);
    t.v_toe[0] = nearest_vertex(P, L.l_toe_tip);
    t.v_toe[1] = nearest_vertex(P, L.r_toe_tip);
    t.v_heel[0] = nearest_vertex(P, L.l_heel);
    t.v_heel[1] = nearest_vertex(P, L.r_heel);
    // Bust centres: the frontmost torso points at nipple height, a hand's width off the midline.
    std::vector<Vec3> normals = vertex_normals(P, b.mesh.triangles);
    for (int side = 0; side < 2; ++side) {
        const double sx = side ? -1.0 : 1.0;
        uint32_t best = 0;
        double bz = -1e30;
        for (uint32_t i = 0; i < P.size(); ++i)
            if (sx * P[i].x > 0.055 && sx * P[i].x < 0.12 && std::fabs(P[i].y - L.nipple_y) < 0.015 && P[i].z > bz) {
                bz = P[i].z;
                best = i;
            }
        t.bust_vertex[side] = best;
    }
    t.v_nipple = t.bust_vertex[0];
    // A dome of radius 9 cm around each bust centre on the front of the chest, a little lower
    // than the centre so the fullness sits below the nipple line as it does under gravity.
    t.bust_weight.assign(P.size(), 0.0);
    for (int side = 0; side < 2; ++side) {
        const Vec3 c = P[t.bust_vertex[side]] + Vec3{0, -0.012, 0};
        for (uint32_t i = 0; i < P.size(); ++i) {
            const double dx = P[i].x - c.x, dy = (P[i].y - c.y) * (P[i].y < c.y ? 1.25 : 0.85);
            const double r2 = (dx * dx + dy * dy) / (0.09 * 0.09);
            if (r2 >= 1 || P[i].z < c.z - 0.09) continue;
            const double front = std::clamp((normals[i].z - 0.05) / 0.45, 0.0, 1.0);
            const double w = (1 - r2) * (1 - r2) * (3 - 2 * front) * front * front;
            t.bust_weight[i] = std::max(t.bust_weight[i], w);
        }
    }
    return t;
}

const TemplateFrame& frame_for(const RiggedBody& b) {
    // One cache entry is enough: callers shape many bodies from one template.
    // Keyed by address and a fingerprint, so another template at the same address is noticed.
    auto fingerprint = [](const RiggedBody& t) {
        const auto& P = t.mesh.positions;
        const size_t n = P.size();
        std::array<double, 8> f{double(n), double(t.mesh.triangles.size()), 0, 0, 0, 0, 0, 0};
        if (n > 0) f = {double(n), double(t.mesh.triangles.size()), P[0].x, P[0].y, P[n / 2].x, P[n / 2].z, P[n - 1].y, t.joints[J_L_WRIST].x};
        return f;
    };
    thread_local const RiggedBody* cached = nullptr;
    thread_local std::array<double, 8> cached_key{};
    thread_local TemplateFrame frame;
    const auto key = fingerprint(b);
    if (cached != &b || cached_key != key) {
        frame = make_frame(b);
        cached = &b;
        cached_key = key;
    }
    return frame;
}

// Shapes the body for a given girth; fills positions and joints (template frame, not yet
// scaled to stature).
void skin_shape(const RiggedBody& b, const TemplateFrame& t, const ShapeParams& s, double girth,
                std::vector<Vec3>& out, std::array<Vec3, JOINT_COUNT>& joints) {
    const auto js = joint_scales(s, girth);
    std::array<Affine, JOINT_COUNT> A;
    for (int j = 0; j < JOINT_COUNT; ++j) {
        const Vec3 d = t.dir[j];
        Vec3 ex = Vec3{1, 0, 0} - d * d.x;
        ex = length(ex) > 1e-6 ? normalize(ex) : Vec3{0, 0, 1};
        const Vec3 ez = cross(d, ex);
        Mat3 m;
        m.add_outer(d, js[j].length);
        if (is_torso_joint(j) || j == J_NECK || j == J_HEAD) {
            m.add_outer(ex, js[j].gx);
            m.add_outer(ez, js[j].gz);
        } else {
            m.add_outer(ex, js[j].gx);
            m.add_outer(ez, js[j].gx);
        }
        A[j].m = m;
        // The torso joints scale girth about one common vertical axis through the middle of
        // the trunk: scaling each about its own (backward-lying) spine joint would offset
        // neighbouring bands and crease the belly where their weights meet.
        A[j].from = is_torso_joint(j) ? Vec3{0, b.joints[j].y, t.torso_axis_z} : b.joints[j];
    }
    // Re-chain the joints down the hierarchy (parents come first).
    for (int j = 0; j < JOINT_COUNT; ++j) {
        const int p = joint_parent(j);
        A[j].to = p < 0 ? A[j].from : A[p].apply(A[j].from);
        joints[j] = A[j].apply(b.joints[j]);
    }
    const auto& P = b.mesh.positions;
    out.resize(P.size());
    for (size_t i = 0; i < P.size(); ++i) {
        Vec3 q{0, 0, 0};
        for (int k = 0; k < SkinWeights::kMax; ++k) {
            const float w = b.skin.weights[i][k];
            if (w > 0) q += A[b.skin.joints[i][k]].apply(P[i]) * double(w);
        }
        out[i] = q;
    }
    if (s.sex == BodySex::female && s.bust > 0) {
        // Prominence 2-7 cm over the male chest (bust minus under-bust depth; sec. 5), fuller
        // with more girth.
        const double amount = (0.02 + 0.05 * std::clamp(s.bust, 0.0, 1.0)) * std::max(0.5, 1.0 + 0.8 * girth);
        const Vec3 dir = normalize(Vec3{0, -0.3, 1});
        for (size_t i = 0; i < P.size(); ++i)
            if (t.bust_weight[i] > 0) out[i] += dir * (amount * t.bust_weight[i]);
    }
}

}  // namespace

const char* sex_name(BodySex sex) { return sex == BodySex::female ? "female" : "male"; }

double target_volume_l(const ShapeParams& p) { return p.bmi * p.height_m * p.height_m / 1.03; }

ShapedBody make_body(const RiggedBody& tmpl, const ShapeParams& params) {
    const TemplateFrame& t = frame_for(tmpl);
    ShapedBody body;
    body.params = params;
    body.params.height_m = std::clamp(params.height_m, 1.2, 2.3);
    const double H = body.params.height_m;
    std::vector<Vec3> pos;
    std::array<Vec3, JOINT_COUNT> joints;
    // Volume after scaling to stature, as a function of girth.
    auto volume_at = [&](double g) {
        skin_shape(tmpl, t, body.params, g, pos, joints);
        double lo = 1e30, hi = -1e30;
        for (const Vec3& p : pos) {
            lo = std::min(lo, p.y);
            hi = std::max(hi, p.y);
        }
        const double s = H / (hi - lo);
        return mesh_volume(pos, tmpl.mesh.triangles) * s * s * s * 1000.0;
    };
    const double target = target_volume_l(body.params);
    // Secant iterations on girth (volume grows smoothly and monotonically with girth).
    double g0 = 0, v0 = volume_at(g0), g1 = 0.2, v1 = volume_at(g1);
    for (int it = 0; it < 12 && std::fabs(v1 - target) > 1e-4 * target; ++it) {
        const double slope = (v1 - v0) / (g1 - g0);
        double g2 = slope > 1e-9 ? g1 + (target - v1) / slope : g1 + 0.1;
        g2 = std::clamp(g2, -0.6, 3.0);
        g0 = g1;
        v0 = v1;
        g1 = g2;
        v1 = volume_at(g1);
    }
    body.girth = g1;
    skin_shape(tmpl, t, body.params, g1, pos, joints);
    double lo = 1e30, hi = -1e30;
    for (const Vec3& p : pos) {
        lo = std::min(lo, p.y);
        hi = std::max(hi, p.y);
    }
    const double s = H / (hi - lo);
    auto place = [&](const Vec3& p) { return Vec3{p.x * s, (p.y - lo) * s, p.z * s}; };
    body.positions.resize(pos.size());
    for (size_t i = 0; i < pos.size(); ++i) body.positions[i] = place(pos[i]);
    for (int j = 0; j < JOINT_COUNT; ++j) body.joints[j] = place(joints[j]);
    const auto& P = body.positions;
    BodyLandmarks& L = body.landmarks;
    L.stature = H;
    L.crotch_y = P[t.v_crotch].y;
    L.navel_y = P[t.v_navel].y;
    L.rib10_y = P[t.v_rib10].y;
    L.xiphoid_y = P[t.v_xiphoid].y;
    L.nipple_y = P[t.v_nipple].y;
    L.sternal_notch_y = P[t.v_notch].y;
    L.chin_y = P[t.v_chin].y;
    L.l_hand_tip = P[t.v_hand[0]];
    L.r_hand_tip = P[t.v_hand[1]];
    L.l_toe_tip = P[t.v_toe[0]];
    L.r_toe_tip = P[t.v_toe[1]];
    L.l_heel = P[t.v_heel[0]];
    L.r_heel = P[t.v_heel[1]];
    body.volume_l = mesh_volume(body.positions, tmpl.mesh.triangles) * 1000.0;
    return body;
}

Rng::Rng(uint64_t seed) {
    uint64_t z = seed;
    for (auto& s : s_) {
        z += 0x9E3779B97F4A7C15ull;
        uint64_t x = z;
        x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
        x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
        s = x ^ (x >> 31);
    }
}

uint64_t Rng::next() {
    auto rotl = [](uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
}

double Rng::uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }

double Rng::normal() {
    // Box-Muller; one value per call keeps the stream simple to reason about.
    double u1 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

ShapeParams sample_shape(Rng& rng, BodySex sex) {
    ShapeParams p;
    p.sex = sex;
    const bool f = sex == BodySex::female;
    p.height_m = std::clamp(rng.normal(f ? 1.629 : 1.756, f ? 0.064 : 0.069), 1.50, 1.95);
    p.bmi = std::clamp(rng.normal(f ? 25.5 : 27.7, f ? 3.5 : 4.0), 18.0, 35.0);
    p.muscularity = std::clamp(rng.normal(0, 0.4), -1.0, 1.0);
    p.leg_length = std::clamp(rng.normal(0, 0.5), -1.0, 1.0);
    p.arm_length = std::clamp(rng.normal(0, 0.5), -1.0, 1.0);
    p.shoulder_width = std::clamp(rng.normal(0, 0.5), -1.0, 1.0);
    p.hip_width = std::clamp(rng.normal(0, 0.5), -1.0, 1.0);
    p.bust = f ? std::clamp(rng.normal(0.5, 0.2), 0.0, 1.0) : 0.0;
    return p;
}

}  // namespace pneuma::baker
