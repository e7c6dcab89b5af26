// The procedural default body as an implicit surface.
//
// A 1.75 m adult in an A-pose (arms 40 degrees from vertical), built from a lofted torso
// (superelliptic cross-sections with separate front and back depths, interpolated between
// anatomical levels), tapered elliptical limb segments, and ellipsoids for the muscles and
// features that give the silhouette its reading (deltoids, pectorals, buttocks, calves,
// patellae, head, jaw, nose, brow, ears), joined with smooth minimums. Landmark heights and
// breadths follow ANSUR II male ratios to stature (Gordon et al. 2014, NATICK/TR-15/007;
// see ../shared/ANTHROPOMETRY.md sections 1 and 4) at a BMI near 24: e.g. crotch 0.482 H,
// hip joint 0.52 H, navel 0.601 H, nipple 0.735 H, acromion 0.82 H, chin 0.87 H; chest
// breadth 0.16 H, hip breadth 0.197 H, biacromial 0.237 H; limb segment lengths after Winter
// (2009) fig. 4.1 (upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, thigh 0.245 H, shank 0.246 H).
// The template needs no sex: the shape space (shape_space.cpp) makes men and women from it.
#include "implicit_body.hpp"

#include <algorithm>
#include <cmath>

namespace pneuma::baker::detail {

namespace {

constexpr double kH = 1.75;

double smin(double a, double b, double k) {
    if (k <= 0) return std::min(a, b);
    const double h = std::max(k - std::fabs(a - b), 0.0) / k;
    return std::min(a, b) - h * h * k * 0.25;
}
double smax(double a, double b, double k) { return -smin(-a, -b, k); }

double sd_ellipsoid(const Vec3& p, const Vec3& c, const Vec3& r) {
    const Vec3 q = p - c;
    const double k0 = std::sqrt((q.x / r.x) * (q.x / r.x) + (q.y / r.y) * (q.y / r.y) + (q.z / r.z) * (q.z / r.z));
    const double k1 = std::sqrt((q.x / (r.x * r.x)) * (q.x / (r.x * r.x)) + (q.y / (r.y * r.y)) * (q.y / (r.y * r.y)) +
                                (q.z / (r.z * r.z)) * (q.z / (r.z * r.z)));
    if (k1 < 1e-12) return -std::min(r.x, std::min(r.y, r.z));
    return k0 * (k0 - 1.0) / k1;
}

// Round cone between spheres (a, r1) and (b, r2): exact distance (I. Quilez's formulation).
double sd_round_cone(const Vec3& p, const Vec3& a, const Vec3& b, double r1, double r2) {
    const Vec3 ba = b - a;
    const double l2 = dot(ba, ba);
    const double rr = r1 - r2;
    const double a2 = l2 - rr * rr;
    const double il2 = 1.0 / l2;
    const Vec3 pa = p - a;
    const double y = dot(pa, ba);
    const double z = y - l2;
    const Vec3 xv = pa * l2 - ba * y;
    const double x2 = dot(xv, xv);
    const double y2 = y * y * l2;
    const double z2 = z * z * l2;
    const double k = (rr > 0 ? 1.0 : (rr < 0 ? -1.0 : 0.0)) * rr * rr * x2;
    if ((z > 0 ? 1.0 : -1.0) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - r2;
    if ((y > 0 ? 1.0 : -1.0) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - r1;
    return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1;
}

// Round cone flattened by `flat` (< 1) along direction `squash` (perpendicular to the axis).
double sd_flat_cone(const Vec3& p, const Vec3& a, const Vec3& b, double r1, double r2, const Vec3& squash, double flat) {
    const Vec3 d = p - a;
    const double s = dot(d, squash);
    const Vec3 q = a + d + squash * (s / flat - s);
    return sd_round_cone(q, a, b, r1, r2) * flat;
}

// Rounded box in a local frame (axes u, v, w through centre c, half extents e, rounding r).
double sd_round_box(const Vec3& p, const Vec3& c, const Vec3& u, const Vec3& v, const Vec3& w, const Vec3& e, double r) {
    const Vec3 d = p - c;
    const Vec3 q{std::fabs(dot(d, u)) - e.x + r, std::fabs(dot(d, v)) - e.y + r, std::fabs(dot(d, w)) - e.z + r};
    const Vec3 qp{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
    return length(qp) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0) - r;
}

// Torso loft: per level (height) the half width, front depth, back depth and centre z.
struct Level {
    double y, a, bf, bb, zc, n;
};
constexpr Level kLevels[] = {
    {0.835, 0.105, 0.060, 0.075, 0.000, 2.2},  // perineum (torso bottom)
    {0.860, 0.128, 0.080, 0.105, 0.000, 2.2},  // crotch, 0.49 H
    {0.890, 0.150, 0.090, 0.122, -0.005, 2.3}, // buttocks, fullest
    {0.930, 0.160, 0.094, 0.114, -0.005, 2.3}, // hip breadth 0.197 H with the thigh tops
    {0.985, 0.153, 0.098, 0.098, -0.005, 2.2}, // iliac crest
    {1.050, 0.146, 0.107, 0.090, 0.000, 2.2},  // waist / navel 0.60 H
    {1.120, 0.146, 0.104, 0.094, 0.000, 2.2},  // 10th rib 0.64 H
    {1.200, 0.150, 0.108, 0.102, -0.005, 2.2}, // lower chest
    {1.280, 0.150, 0.118, 0.110, -0.010, 2.1}, // nipple 0.735 H
    {1.340, 0.152, 0.112, 0.110, -0.015, 2.2}, // axilla 0.765 H (latissimus)
    {1.395, 0.140, 0.088, 0.098, -0.020, 2.3}, // shoulder girdle 0.80 H
    {1.440, 0.105, 0.060, 0.078, -0.025, 2.3}, // above the clavicles
    {1.480, 0.060, 0.045, 0.058, -0.025, 2.0}, // neck base (top of the loft)
};
constexpr int kLevelCount = sizeof(kLevels) / sizeof(kLevels[0]);

// Cubic Hermite interpolation of one level field with finite-difference tangents.
double profile(double y, double Level::*field) {
    if (y <= kLevels[0].y) return kLevels[0].*field;
    if (y >= kLevels[kLevelCount - 1].y) return kLevels[kLevelCount - 1].*field;
    int i = 0;
    while (kLevels[i + 1].y < y) ++i;
    const Level& l0 = kLevels[i];
    const Level& l1 = kLevels[i + 1];
    auto slope = [&](int k) {
        const int a = std::max(k - 1, 0), b = std::min(k + 1, kLevelCount - 1);
        return (kLevels[b].*field - kLevels[a].*field) / (kLevels[b].y - kLevels[a].y);
    };
    const double h = l1.y - l0.y;
    const double t = (y - l0.y) / h;
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * (l0.*field) + (t3 - 2 * t2 + t) * h * slope(i) + (-2 * t3 + 3 * t2) * (l1.*field) +
           (t3 - t2) * h * slope(i + 1);
}

}  // namespace

ImplicitBody::ImplicitBody() {
    auto& j = joints_;
    j[J_HIPS] = {0, 0.925, -0.005};
    j[J_SPINE] = {0, 1.050, -0.050};
    j[J_SPINE1] = {0, 1.155, -0.060};
    j[J_SPINE2] = {0, 1.260, -0.065};
    j[J_CHEST] = {0, 1.370, -0.060};
    j[J_NECK] = {0, 1.480, -0.040};
    j[J_HEAD] = {0, 1.590, -0.020};
    const double ab = 40.0 * M_PI / 180.0, fa = 44.0 * M_PI / 180.0;
    const Vec3 clav{0.020, 1.430, 0.020}, shoulder{0.180, 1.405, -0.030};
    const Vec3 elbow = shoulder + Vec3{std::sin(ab), -std::cos(ab), 0} * 0.315 + Vec3{0, 0, -0.010};
    const Vec3 wrist = elbow + Vec3{std::sin(fa), -std::cos(fa), 0} * 0.255 + Vec3{0, 0, 0.015};
    const Vec3 hand_dir = normalize(Vec3{std::sin(fa + 0.04), -std::cos(fa + 0.04), 0.0});
    const Vec3 hip{0.088, 0.915, 0.000}, knee{0.106, 0.490, 0.010}, ankle{0.118, 0.078, -0.020}, toe{0.128, 0.022, 0.135};
    j[J_L_CLAVICLE] = clav;
    j[J_L_SHOULDER] = shoulder;
    j[J_L_ELBOW] = elbow;
    j[J_L_WRIST] = wrist;
    j[J_L_HIP] = hip;
    j[J_L_KNEE] = knee;
    j[J_L_ANKLE] = ankle;
    j[J_L_TOE] = toe;
    auto mirror = [](Vec3 v) { return Vec3{-v.x, v.y, v.z}; };
    j[J_R_CLAVICLE] = mirror(clav);
    j[J_R_SHOULDER] = mirror(shoulder);
    j[J_R_ELBOW] = mirror(elbow);
    j[J_R_WRIST] = mirror(wrist);
    j[J_R_HIP] = mirror(hip);
    j[J_R_KNEE] = mirror(knee);
    j[J_R_ANKLE] = mirror(ankle);
    j[J_R_TOE] = mirror(toe);
    BodyLandmarks& l = landmarks_;
    l.stature = kH;
    l.crotch_y = 0.840;
    l.navel_y = 1.052;
    l.rib10_y = 1.117;
    l.xiphoid_y = 1.255;
    l.nipple_y = 1.285;
    l.sternal_notch_y = 1.432;
    l.chin_y = 1.522;
    l.l_hand_tip = wrist + hand_dir * 0.19;
    l.r_hand_tip = mirror(l.l_hand_tip);
    l.l_toe_tip = {0.130, 0.015, 0.205};
    l.r_toe_tip = mirror(l.l_toe_tip);
    l.l_heel = {0.116, 0.010, -0.085};
    l.r_heel = mirror(l.l_heel);
}

double ImplicitBody::torso(const Vec3& p) const {
    const double y = p.y;
    const double a = profile(y, &Level::a), bf = profile(y, &Level::bf), bb = profile(y, &Level::bb);
    const double zc = profile(y, &Level::zc), n = profile(y, &Level::n);
    const double dx = p.x, dz = p.z - zc;
    const double b = dz > 0 ? bf : bb;
    const double r = std::sqrt(dx * dx + dz * dz);
    double d;
    if (r < 1e-9) d = -std::min(a, b);
    else {
        const double rho = std::pow(std::pow(std::fabs(dx) / a, n) + std::pow(std::fabs(dz) / b, n), 1.0 / n);
        d = r * (1.0 - 1.0 / rho);
    }
    d = smax(d, kLevels[0].y - y, 0.05);
    d = smax(d, y - kLevels[kLevelCount - 1].y, 0.02);
    // Pectorals, shoulder blades and buttocks on the loft.
    const double ax = std::fabs(p.x);
    const Vec3 q{ax, p.y, p.z};
    d = smin(d, sd_ellipsoid(q, {0.068, 1.305, 0.055}, {0.075, 0.058, 0.055}), 0.04);
    d = smin(d, sd_ellipsoid(q, {0.075, 1.320, -0.075}, {0.065, 0.085, 0.040}), 0.04);
    d = smin(d, sd_ellipsoid(q, {0.072, 0.895, -0.060}, {0.090, 0.095, 0.075}), 0.035);
    // A shallow gluteal cleft and a spinal groove.
    d = smax(d, -sd_round_cone(p, {0, 0.850, -0.135}, {0, 0.960, -0.125}, 0.006, 0.004), 0.02);
    d = smax(d, -sd_round_cone(p, {0, 1.040, -0.100}, {0, 1.330, -0.125}, 0.005, 0.005), 0.025);
    return d;
}

double ImplicitBody::arm(const Vec3& p, double side) const {
    const Vec3 q{p.x * side, p.y, p.z};
    const Vec3& s = joints_[J_L_SHOULDER];
    const Vec3& e = joints_[J_L_ELBOW];
    const Vec3& w = joints_[J_L_WRIST];
    const Vec3 z{0, 0, 1};
    // Trapezius slope from the neck to the shoulder, and the deltoid cap.
    double d = sd_round_cone(q, {0.035, 1.475, -0.045}, {0.165, 1.430, -0.040}, 0.048, 0.040);
    d = smin(d, sd_ellipsoid(q, s + Vec3{0.012, 0.000, 0.000}, {0.052, 0.060, 0.056}), 0.05);
    const Vec3 ua = normalize(e - s);
    const Vec3 side_dir = normalize(cross(ua, z));  // in the frontal plane, across the arm
    double arm = sd_flat_cone(q, s, e, 0.047, 0.038, side_dir, 0.9);
    arm = smin(arm, sd_ellipsoid(q, s + ua * 0.17 + Vec3{0, 0, 0.022}, {0.032, 0.060, 0.030}), 0.03);  // biceps
    const Vec3 fa = normalize(w - e);
    const Vec3 fa_side = normalize(cross(fa, z));
    arm = smin(arm, sd_flat_cone(q, e, w, 0.039, 0.026, fa_side, 0.72), 0.025);
    arm = smin(arm, sd_flat_cone(q, e + fa * 0.02, e + fa * 0.15, 0.040, 0.030, fa_side, 0.85), 0.03);  // forearm muscles
    // Hand: palm, finger block, thumb. Palms face the thighs; the hand is wide along z.
    const Vec3 hd = normalize(landmarks_.l_hand_tip - w);
    const Vec3 thick = normalize(cross(hd, z));
    double hand = sd_round_box(q, w + hd * 0.052, hd, z, thick, {0.050, 0.042, 0.019}, 0.016);
    hand = smin(hand, sd_round_box(q, w + hd * 0.138, hd, z, thick, {0.045, 0.038, 0.013}, 0.012), 0.015);
    hand = smin(hand, sd_round_cone(q, w + hd * 0.025 + z * 0.028, w + hd * 0.085 + z * 0.060 + thick * 0.008, 0.013, 0.010), 0.012);
    arm = smin(arm, hand, 0.015);
    return smin(d, arm, 0.03);
}

double ImplicitBody::leg(const Vec3& p, double side) const {
    const Vec3 q{p.x * side, p.y, p.z};
    const Vec3& k = joints_[J_L_KNEE];
    const Vec3& a = joints_[J_L_ANKLE];
    double d = sd_round_cone(q, {0.088, 0.850, -0.005}, k, 0.088, 0.054);
    d = smin(d, sd_ellipsoid(q, {0.110, 0.760, 0.022}, {0.060, 0.120, 0.058}), 0.04);  // quadriceps
    d = smin(d, sd_ellipsoid(q, k + Vec3{0, 0.005, 0.045}, {0.034, 0.038, 0.022}), 0.02);  // patella
    d = smin(d, sd_round_cone(q, k, a, 0.051, 0.031), 0.03);
    d = smin(d, sd_ellipsoid(q, {0.110, 0.355, -0.022}, {0.048, 0.105, 0.050}), 0.04);  // calf
    // Foot: ankle, heel, midfoot and toes; the sole is cut flat at y = 0 below.
    double foot = sd_round_cone(q, a, {0.118, 0.045, -0.010}, 0.033, 0.038);
    foot = smin(foot, sd_ellipsoid(q, {0.116, 0.035, -0.045}, {0.035, 0.046, 0.046}), 0.02);
    foot = smin(foot, sd_ellipsoid(q, {0.122, 0.032, 0.065}, {0.046, 0.042, 0.105}), 0.03);
    foot = smin(foot, sd_ellipsoid(q, {0.128, 0.018, 0.160}, {0.048, 0.024, 0.050}), 0.02);
    d = smin(d, foot, 0.03);
    return d;
}

double ImplicitBody::head(const Vec3& p) const {
    const Vec3 q{std::fabs(p.x), p.y, p.z};
    double d = sd_round_cone(p, {0, 1.455, -0.030}, {0, 1.585, -0.010}, 0.058, 0.052);  // neck
    double h = sd_ellipsoid(p, {0, 1.652, -0.008}, {0.076, 0.098, 0.097});             // cranium
    h = smin(h, sd_ellipsoid(p, {0, 1.585, 0.030}, {0.062, 0.078, 0.072}), 0.03);      // face
    h = smin(h, sd_ellipsoid(p, {0, 1.540, 0.052}, {0.046, 0.030, 0.042}), 0.025);     // jaw / chin
    h = smin(h, sd_ellipsoid(p, {0, 1.640, 0.070}, {0.062, 0.020, 0.030}), 0.02);      // brow
    h = smin(h, sd_round_cone(p, {0, 1.622, 0.096}, {0, 1.588, 0.118}, 0.011, 0.014), 0.012);  // nose
    h = smin(h, sd_ellipsoid(q, {0.074, 1.612, -0.008}, {0.016, 0.032, 0.020}), 0.01);  // ears
    h = smax(h, -sd_ellipsoid(q, {0.034, 1.620, 0.100}, {0.018, 0.012, 0.014}), 0.012); // eye sockets
    h = smin(h, sd_ellipsoid(q, {0.034, 1.620, 0.088}, {0.013, 0.010, 0.010}), 0.006);  // eyes
    return smin(d, h, 0.025);
}

double ImplicitBody::value(const Vec3& p) const {
    // Distance from p to a box bounds each group's field from below, so a group can be
    // skipped where it cannot change the smooth union (farther than the blend radius).
    auto box_gap = [&](const Vec3& lo, const Vec3& hi) {
        const double dx = std::max({lo.x - p.x, 0.0, p.x - hi.x});
        const double dy = std::max({lo.y - p.y, 0.0, p.y - hi.y});
        const double dz = std::max({lo.z - p.z, 0.0, p.z - hi.z});
        return std::sqrt(dx * dx + dy * dy + dz * dz);
    };
    const double ax = std::fabs(p.x);
    double d = torso(p);
    if (box_gap({-0.09, 1.40, -0.12}, {0.09, 1.76, 0.14}) < d + 0.03) d = smin(d, head(p), 0.03);
    const Vec3 pa{ax, p.y, p.z};
    auto gap_side = [&](const Vec3& lo, const Vec3& hi) {
        const double dx = std::max({lo.x - pa.x, 0.0, pa.x - hi.x});
        const double dy = std::max({lo.y - pa.y, 0.0, pa.y - hi.y});
        const double dz = std::max({lo.z - pa.z, 0.0, pa.z - hi.z});
        return std::sqrt(dx * dx + dy * dy + dz * dz);
    };
    if (gap_side({-0.02, 0.78, -0.11}, {0.76, 1.53, 0.12}) < d + 0.035) d = smin(d, arm(p, p.x >= 0 ? 1.0 : -1.0), 0.035);
    if (gap_side({-0.01, -0.02, -0.16}, {0.20, 1.00, 0.26}) < d + 0.06) d = smin(d, leg(p, p.x >= 0 ? 1.0 : -1.0), 0.06);
    return smax(d, -p.y, 0.008);  // flat soles on y = 0
}

double ImplicitBody::sizing(const Vec3& p) const {
    auto bump = [&](const Vec3& c, double r) {
        const Vec3 d = p - c;
        return std::exp(-dot(d, d) / (r * r));
    };
    const Vec3 lh = (joints_[J_L_WRIST] + landmarks_.l_hand_tip) * 0.5;
    const Vec3 rh = (joints_[J_R_WRIST] + landmarks_.r_hand_tip) * 0.5;
    double s = 1.0;
    s -= 0.40 * bump({0, 1.62, 0.03}, 0.11);
    s -= 0.45 * std::max(bump(lh, 0.09), bump(rh, 0.09));
    s -= 0.25 * std::max(bump({0.125, 0.04, 0.07}, 0.10), bump({-0.125, 0.04, 0.07}, 0.10));
    return std::max(s, 0.5);
}

}  // namespace pneuma::baker::detail
