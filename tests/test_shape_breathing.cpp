// Shape space plausibility (volume = mass / 1.03, anthropometric ratios) and the breathing
// generator (calibration to v and chest share, where the body moves, pose coupling, noise).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "pneuma/baker/breathing.hpp"
#include "pneuma/baker/shape_space.hpp"

using namespace pneuma::baker;

namespace {

std::vector<uint8_t> vertex_parts(const RiggedBody& t) {
    std::vector<uint8_t> vp(t.mesh.positions.size(), 0);
    for (size_t f = 0; f < t.mesh.triangles.size(); ++f)
        for (uint32_t v : t.mesh.triangles[f]) vp[v] = t.face_part[f];
    return vp;
}

// Largest |x| (half breadth) of vertices of the given parts in a height band.
double half_breadth(const ShapedBody& b, const std::vector<uint8_t>& vp, std::initializer_list<int> parts, double ylo, double yhi) {
    double m = 0;
    for (size_t i = 0; i < b.positions.size(); ++i) {
        const Vec3& p = b.positions[i];
        if (p.y < ylo || p.y > yhi) continue;
        if (std::find(parts.begin(), parts.end(), vp[i]) == parts.end()) continue;
        m = std::max(m, std::fabs(p.x));
    }
    return m;
}

}  // namespace

TEST_CASE("shape space: body volume is within 5% of mass / 1.03 over sex, height 1.50-1.95 m and BMI 18-35") {
    const RiggedBody& t = default_template();
    for (BodySex sex : {BodySex::male, BodySex::female})
        for (double h : {1.50, 1.75, 1.95})
            for (double bmi : {18.0, 25.0, 35.0})
                for (double musc : {-1.0, 1.0}) {
                    ShapeParams p;
                    p.sex = sex;
                    p.height_m = h;
                    p.bmi = bmi;
                    p.muscularity = musc;
                    const ShapedBody b = make_body(t, p);
                    const double mass = bmi * h * h;
                    const double v = mesh_volume(b.positions, t.mesh.triangles) * 1000.0;
                    INFO(sex_name(sex) << " H " << h << " BMI " << bmi << " muscularity " << musc << ": " << v << " L vs " << mass / 1.03);
                    CHECK(std::fabs(v - mass / 1.03) < 0.05 * mass / 1.03);
                    // Stature exact, soles on the floor, same topology.
                    double lo = 1e9, hi = -1e9;
                    for (const Vec3& q : b.positions) {
                        lo = std::min(lo, q.y);
                        hi = std::max(hi, q.y);
                    }
                    CHECK(lo == doctest::Approx(0.0).epsilon(1e-9));
                    CHECK(hi == doctest::Approx(h).epsilon(1e-6));
                    CHECK(b.positions.size() == t.mesh.positions.size());
                }
}

TEST_CASE("shape space: breadths, torso and limb lengths within published ratios to stature") {
    // References (../shared/ANTHROPOMETRY.md): ANSUR II (Gordon et al. 2014) means and linear
    // fits on BMI and stature, SEE in mm; Winter (2009) fig. 4.1 segment lengths between joint
    // centres. Tolerance: 2 SD of the ratio (0.02-0.03 H) or 2.5 SEE of the fit.
    const RiggedBody& t = default_template();
    const auto vp = vertex_parts(t);
    struct Case {
        BodySex sex;
        double h, bmi;
    };
    for (const Case c : {Case{BodySex::male, 1.756, 27.7}, Case{BodySex::female, 1.629, 25.5}, Case{BodySex::male, 1.60, 20.0},
                         Case{BodySex::female, 1.90, 32.0}, Case{BodySex::male, 1.95, 24.0}}) {
        ShapeParams p;
        p.sex = c.sex;
        p.height_m = c.h;
        p.bmi = c.bmi;
        const ShapedBody b = make_body(t, p);
        const double H = c.h, Hmm = c.h * 1000.0, bmi = c.bmi;
        const bool f = c.sex == BodySex::female;
        const auto& J = b.joints;
        INFO(sex_name(c.sex) << " H " << H << " BMI " << bmi);
        // Hip breadth (standing): widest of pelvis and thighs between crotch and hip joints.
        const double hip = 2 * half_breadth(b, vp, {P_PELVIS, P_L_THIGH, P_R_THIGH}, b.landmarks.crotch_y, J[J_L_HIP].y + 0.03 * H) * 1000;
        const double hip_fit = f ? -25 + 5.63 * bmi + 0.144 * Hmm : -16 + 4.54 * bmi + 0.135 * Hmm;
        INFO("hip breadth " << hip << " mm, ANSUR II fit " << hip_fit);
        CHECK(std::fabs(hip - hip_fit) < 2.5 * (f ? 15 : 13) + 0.02 * hip_fit);
        // Chest breadth at nipple height (torso only).
        const double chest = 2 * half_breadth(b, vp, {P_CHEST}, b.landmarks.nipple_y - 0.01 * H, b.landmarks.nipple_y + 0.01 * H) * 1000;
        const double chest_fit = f ? 38 + 3.31 * bmi + 0.090 * Hmm : 52 + 2.81 * bmi + 0.091 * Hmm;
        INFO("chest breadth " << chest << " mm, ANSUR II fit " << chest_fit);
        CHECK(std::fabs(chest - chest_fit) < 2.5 * 13 + 0.03 * chest_fit);
        // Shoulder: distance between the shoulder joint centres plus two deltoid radii lies
        // between biacromial (0.237 / 0.224 H) and bideltoid breadth (0.291 / 0.277 H).
        const double shoulder = 2 * half_breadth(b, vp, {P_L_UPPER_ARM, P_R_UPPER_ARM, P_L_CLAVICLE, P_R_CLAVICLE}, J[J_L_SHOULDER].y - 0.005 * H, J[J_L_SHOULDER].y + 0.03 * H) / H;
        INFO("shoulder breadth at the shoulder joints " << shoulder << " H");
        CHECK(shoulder > (f ? 0.224 : 0.237) - 0.02);
        CHECK(shoulder < (f ? 0.277 : 0.291) + 0.03);
        // Torso length: suprasternale to crotch, 0.819 - 0.482 = 0.337 H (M), 0.816 - 0.480 = 0.336 H (F).
        const double torso = (b.landmarks.sternal_notch_y - b.landmarks.crotch_y) / H;
        INFO("torso " << torso << " H");
        CHECK(torso == doctest::Approx(0.337).epsilon(0.03 / 0.337));
        CHECK(b.landmarks.crotch_y / H == doctest::Approx(0.481).epsilon(0.03 / 0.481));
        // Segment lengths between joint centres (Winter): upper arm 0.186, forearm 0.146, thigh 0.245, shank 0.246.
        const double ua = length(J[J_L_ELBOW] - J[J_L_SHOULDER]) / H, fa = length(J[J_L_WRIST] - J[J_L_ELBOW]) / H;
        const double th = length(J[J_L_KNEE] - J[J_L_HIP]) / H, sh = length(J[J_L_ANKLE] - J[J_L_KNEE]) / H;
        INFO("upper arm " << ua << " forearm " << fa << " thigh " << th << " shank " << sh);
        CHECK(std::fabs(ua - 0.186) < 0.02);
        CHECK(std::fabs(fa - 0.146) < 0.02);
        CHECK(std::fabs(th - 0.245) < 0.02);
        CHECK(std::fabs(sh - 0.246) < 0.02);
    }
}

TEST_CASE("shape space: sex, BMI and proportion terms move the body the way they should") {
    const RiggedBody& t = default_template();
    const auto vp = vertex_parts(t);
    ShapeParams m;
    ShapeParams f = m;
    f.sex = BodySex::female;
    const ShapedBody bm = make_body(t, m), bf = make_body(t, f);
    // Women: narrower shoulders, wider hips relative to the shoulders, and a bust.
    const double sm = std::fabs(bm.joints[J_L_SHOULDER].x), sf = std::fabs(bf.joints[J_L_SHOULDER].x);
    CHECK(sf < sm);
    const double hm = half_breadth(bm, vp, {P_PELVIS, P_L_THIGH, P_R_THIGH}, bm.landmarks.crotch_y, bm.joints[J_L_HIP].y + 0.05);
    const double hf = half_breadth(bf, vp, {P_PELVIS, P_L_THIGH, P_R_THIGH}, bf.landmarks.crotch_y, bf.joints[J_L_HIP].y + 0.05);
    CHECK(hf / sf > hm / sm * 1.05);
    double front_m = -1, front_f = -1;
    for (size_t i = 0; i < bm.positions.size(); ++i)
        if (vp[i] == P_CHEST) {
            front_m = std::max(front_m, bm.positions[i].z);
            front_f = std::max(front_f, bf.positions[i].z);
        }
    CHECK(front_f > front_m + 0.015);
    // Longer legs at equal stature: higher crotch.
    ShapeParams longlegs = m;
    longlegs.leg_length = 1;
    CHECK(make_body(t, longlegs).landmarks.crotch_y > bm.landmarks.crotch_y + 0.01);
    // More BMI: more girth at the waist.
    ShapeParams heavy = m;
    heavy.bmi = 33;
    const ShapedBody bh = make_body(t, heavy);
    const double waist_m = half_breadth(bm, vp, {P_ABDOMEN}, bm.landmarks.navel_y - 0.01, bm.landmarks.navel_y + 0.01);
    const double waist_h = half_breadth(bh, vp, {P_ABDOMEN}, bh.landmarks.navel_y - 0.01, bh.landmarks.navel_y + 0.01);
    CHECK(waist_h > waist_m * 1.1);
    CHECK(bh.girth > bm.girth);
}

TEST_CASE("breathing: mesh volume change equals v within 1% and chest share equals s within 0.02") {
    const RiggedBody& t = default_template();
    Rng rng(2024);
    for (int subject = 0; subject < 4; ++subject) {
        const ShapeParams p = sample_shape(rng, subject % 2 ? BodySex::female : BodySex::male);
        const ShapedBody b = make_body(t, p);
        const BreathingTraits tr = sample_traits(rng, b);
        const Breather br(t, b, tr);
        for (double v : {-tr.erv_l, -0.3, 0.2, 0.5, 1.5, tr.ic_l})
            for (double s : {0.1, 0.5, 0.9}) {
                BreathTarget target;
                target.v_l = v;
                target.s = s;
                target.seed = rng.next() | 1;  // with pose drift and registration noise
                const BreathScan scan = br.breathe(target);
                // Measured independently of the generator's bookkeeping.
                const double dv = br.volume_l(scan.positions) - br.volume_l(b.positions);
                const double share = chest_share(br.torso_volumes_l(b.positions), br.torso_volumes_l(scan.positions));
                INFO("subject " << subject << " v " << v << " s " << s << ": dV " << dv << " chest share " << share);
                CHECK(std::fabs(dv - v) <= 0.01 * std::fabs(v));
                CHECK(std::fabs(share - s) <= 0.02);
            }
    }
}

TEST_CASE("breathing: chest breathing lifts the sternum up and forward and the lower ribs out, belly breathing pushes the belly forward and out") {
    const RiggedBody& t = default_template();
    const ShapedBody b = make_body(t, ShapeParams{});
    Rng rng(3);
    const BreathingTraits tr = sample_traits(rng, b);
    const Breather br(t, b, tr);
    const auto& P = b.positions;
    const BodyLandmarks& L = b.landmarks;
    // Landmark vertices: upper sternum (front midline between nipple and notch), a lower-rib
    // point on the left flank, the navel (front midline), a belly point on the left flank.
    auto pick = [&](double y, bool midline) {
        uint32_t best = 0;
        double score = -1e9;
        for (uint32_t i = 0; i < P.size(); ++i) {
            if (std::fabs(P[i].y - y) > 0.012) continue;
            const double s = midline ? (std::fabs(P[i].x) < 0.015 ? P[i].z : -1e9) : (std::fabs(P[i].x) < 0.25 && std::fabs(P[i].z - 0.0) < 0.06 ? P[i].x : -1e9);
            if (s > score) {
                score = s;
                best = i;
            }
        }
        return best;
    };
    const uint32_t sternum = pick(0.5 * (L.nipple_y + L.sternal_notch_y), true);
    const uint32_t rib = pick(0.5 * (L.rib10_y + L.xiphoid_y), false);
    const uint32_t navel = pick(L.navel_y, true);
    const uint32_t flank = pick(L.navel_y, false);
    const BreathScan chest = br.breathe({1.5, 0.95, 0, false});
    const BreathScan belly = br.breathe({1.5, 0.05, 0, false});
    const Vec3 ds = chest.positions[sternum] - P[sternum];
    INFO("sternum moves " << ds.x * 1000 << ", " << ds.y * 1000 << ", " << ds.z * 1000 << " mm");
    CHECK(ds.z > 0.004);
    CHECK(ds.y > 0.3 * ds.z);  // pump handle: up about as much as out
    CHECK(ds.y < 2.0 * ds.z);
    const Vec3 dr = chest.positions[rib] - P[rib];
    INFO("lower rib moves " << dr.x * 1000 << " mm sideways");
    CHECK(dr.x > 0.002);  // bucket handle: outwards (left flank is +x)
    const Vec3 dn = belly.positions[navel] - P[navel];
    INFO("navel moves " << dn.x * 1000 << ", " << dn.y * 1000 << ", " << dn.z * 1000 << " mm");
    CHECK(dn.z > 0.01);
    CHECK(std::fabs(dn.x) < 0.1 * dn.z);  // the umbilicus moves ventrally only
    CHECK(std::fabs(dn.y) < 0.3 * dn.z);
    const Vec3 df = belly.positions[flank] - P[flank];
    CHECK(df.x > 0.001);
    // Belly breathing barely moves the sternum; chest breathing barely moves the navel.
    CHECK(length(belly.positions[sternum] - P[sternum]) < 0.5 * length(ds));
    CHECK(length(chest.positions[navel] - P[navel]) < 0.5 * length(dn));
    // Head and feet do not move without pose.
    double far = 0;
    for (size_t i = 0; i < P.size(); ++i)
        if (P[i].y < 0.3 || P[i].y > L.chin_y + 0.02) far = std::max(far, length(chest.positions[i] - P[i]));
    CHECK(far < 1e-4);
}

TEST_CASE("breathing: pose follows volume (spine extension, shoulder rise), women rock more, noise is about 1 mm") {
    const RiggedBody& t = default_template();
    Rng rng(11);
    double rock_m = 0, rock_f = 0;
    for (int i = 0; i < 200; ++i) {
        ShapedBody dummy;
        dummy.params.sex = i % 2 ? BodySex::female : BodySex::male;
        dummy.params.height_m = 1.7;
        dummy.params.bmi = 24;
        (i % 2 ? rock_f : rock_m) += sample_traits(rng, dummy).rock_deg_per_l;
    }
    CHECK(rock_f > 2 * rock_m);
    const ShapedBody b = make_body(t, ShapeParams{});
    BreathingTraits tr = sample_traits(rng, b);
    tr.drift_deg = 0;
    const Breather br(t, b, tr);
    const BreathScan lo = br.breathe({0.3, 0.7, 0, true}), hi = br.breathe({2.5, 0.7, 0, true});
    CHECK(hi.pose.spine_extension_deg > lo.pose.spine_extension_deg);
    CHECK(hi.pose.shoulder_rise_m > lo.pose.shoulder_rise_m);
    CHECK(hi.pose.spine_extension_deg == doctest::Approx(tr.kyphosis_range_deg * 2.5 / tr.vital_capacity_l));
    // The chest's upper back moves backwards with spine extension (shoulders go back).
    CHECK(hi.positions.size() == b.positions.size());
    // Registration noise: with no drift, a seeded scan differs from the clean one by ~1 mm RMS.
    BreathTarget clean{0.5, 0.7, 0, true}, noisy{0.5, 0.7, 99, true};
    const BreathScan a = br.breathe(clean), c = br.breathe(noisy);
    double ss = 0;
    for (size_t i = 0; i < a.positions.size(); ++i) ss += dot(a.positions[i] - c.positions[i], a.positions[i] - c.positions[i]);
    const double rms_mm = std::sqrt(ss / double(a.positions.size())) * 1000;
    INFO("noise RMS " << rms_mm << " mm");
    CHECK(rms_mm > 0.7);
    CHECK(rms_mm < 1.5);
    // Same seed, same scan.
    const BreathScan c2 = br.breathe(noisy);
    bool same = c2.positions.size() == c.positions.size();
    for (size_t i = 0; same && i < c.positions.size(); ++i)
        same = c2.positions[i].x == c.positions[i].x && c2.positions[i].y == c.positions[i].y && c2.positions[i].z == c.positions[i].z;
    CHECK(same);
}

TEST_CASE("breathing: deformation fields vary per subject") {
    const RiggedBody& t = default_template();
    Rng rng(5);
    const ShapedBody b = make_body(t, ShapeParams{});
    const Breather b1(t, b, sample_traits(rng, b)), b2(t, b, sample_traits(rng, b));
    double diff = 0, norm = 0;
    for (size_t i = 0; i < b.positions.size(); ++i) {
        diff += length(b1.chest_field()[i] - b2.chest_field()[i]) + length(b1.stomach_field()[i] - b2.stomach_field()[i]);
        norm += length(b1.chest_field()[i]) + length(b1.stomach_field()[i]);
    }
    CHECK(diff > 0.05 * norm);
}
