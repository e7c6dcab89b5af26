// The physiological breathing generator (see breathing.hpp for the model and its sources).
#include "pneuma/baker/breathing.hpp"

#include <algorithm>
#include <cmath>

#include "mat3.hpp"

namespace pneuma::baker {

namespace {

using detail::Mat3;
using detail::Rigid;

constexpr double kDeg = M_PI / 180.0;

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

// Raised-cosine bump: 1 at `peak`, 0 at `lo` and `hi` and beyond.
double bump(double y, double lo, double peak, double hi) {
    if (y <= lo || y >= hi) return 0;
    const double t = y < peak ? (peak - y) / (peak - lo) : (y - peak) / (hi - peak);
    return 0.5 * (1 + std::cos(M_PI * std::clamp(t, 0.0, 1.0)));
}

// Per-vertex fraction of incident faces with the given region, then Laplacian-smoothed.
std::vector<double> region_mask(const RiggedBody& t, const Adjacency& adj, uint8_t region, int rounds) {
    const size_t n = t.mesh.positions.size();
    std::vector<double> hit(n, 0), count(n, 0);
    for (size_t f = 0; f < t.mesh.triangles.size(); ++f)
        for (uint32_t v : t.mesh.triangles[f]) {
            count[v] += 1;
            if (t.face_region[f] == region) hit[v] += 1;
        }
    std::vector<double> m(n), next(n);
    for (size_t v = 0; v < n; ++v) m[v] = count[v] > 0 ? hit[v] / count[v] : 0;
    for (int r = 0; r < rounds; ++r) {
        for (uint32_t v = 0; v < n; ++v) {
            double acc = 0;
            const auto nb = adj.of(v);
            for (uint32_t u : nb) acc += m[u];
            next[v] = nb.empty() ? m[v] : 0.5 * m[v] + 0.5 * acc / double(nb.size());
        }
        m.swap(next);
    }
    return m;
}

void smooth_field(const Adjacency& adj, std::vector<Vec3>& f, int rounds) {
    std::vector<Vec3> next(f.size());
    for (int r = 0; r < rounds; ++r) {
        for (uint32_t v = 0; v < f.size(); ++v) {
            Vec3 acc{0, 0, 0};
            const auto nb = adj.of(v);
            for (uint32_t u : nb) acc += f[u];
            next[v] = nb.empty() ? f[v] : f[v] * 0.5 + acc * (0.5 / double(nb.size()));
        }
        f.swap(next);
    }
}

Mat3 euler_xyz(const std::array<double, 3>& deg) {
    return detail::rotation({0, 0, 1}, deg[2] * kDeg) * detail::rotation({0, 1, 0}, deg[1] * kDeg) *
           detail::rotation({1, 0, 0}, deg[0] * kDeg);
}

// How much of the random drift each joint gets (relative to traits.drift_deg).
constexpr double kDriftScale[JOINT_COUNT] = {
    0.3, 0.4, 0.3, 0.3, 0.3, 1.0, 1.5,  // hips spine spine1 spine2 chest neck head
    0.5, 1.5, 1.5, 1.0,                 // left arm
    0.5, 1.5, 1.5, 1.0,                 // right arm
    0.4, 0.4, 0.5, 0.0,                 // left leg
    0.4, 0.4, 0.5, 0.0};

}  // namespace

BreathingTraits sample_traits(Rng& rng, const ShapedBody& body) {
    BreathingTraits t;
    const bool f = body.params.sex == BodySex::female;
    const double h_cm = body.params.height_m * 100.0;
    t.age = rng.uniform(20, 60);
    // GLI static lung volumes (Hall et al., ERJ 2021), with a 8% SD individual factor.
    const double vc = f ? std::exp(-9.2306 - 0.00552 * t.age + 2.1168 * std::log(h_cm))
                        : std::exp(-10.134 - 0.00353 * t.age + 2.308 * std::log(h_cm));
    t.vital_capacity_l = vc * std::clamp(rng.normal(1.0, 0.08), 0.8, 1.2);
    // ERV about 30% of VC (GLI: 1.6 of 5.4 L men, 1.2 of 4.0 L women).
    t.erv_l = t.vital_capacity_l * 0.30 * std::clamp(rng.normal(1.0, 0.1), 0.75, 1.25);
    t.ic_l = t.vital_capacity_l - t.erv_l;
    // Resting tidal volume 6-8 mL/kg.
    const double mass = body.params.bmi * body.params.height_m * body.params.height_m;
    t.tidal_l = std::clamp(0.007 * mass * rng.normal(1.0, 0.12), 0.3, 0.9);
    // Standing quiet breathing is rib-cage led (abdomen ~1/4 seated, Agostoni & Mognoni 1968);
    // women a little more with the upper rib cage.
    t.normal_share = f ? rng.uniform(0.62, 0.85) : rng.uniform(0.55, 0.80);
    t.pump = std::clamp(rng.normal(f ? 0.70 : 0.58, 0.07), 0.4, 0.9);
    const double fat = std::max(0.0, body.girth);
    t.belly_peak = std::clamp(rng.normal(0.0, 0.01) - 0.02 * fat, -0.04, 0.03);
    t.belly_lateral = std::clamp(rng.normal(0.35, 0.08) + 0.1 * fat, 0.15, 0.6);
    t.kyphosis_range_deg = std::clamp(rng.normal(16, 5), 5.0, 28.0);
    t.shoulder_rise_m = std::clamp(rng.normal(0.006, 0.002), 0.002, 0.012);
    t.rock_deg_per_l = std::max(0.0, f ? rng.normal(0.6, 0.2) : rng.normal(0.2, 0.1));
    t.drift_deg = std::clamp(rng.normal(1.0, 0.3), 0.3, 2.0);
    t.noise_mm = 1.0;
    return t;
}

Breather::Breather(const RiggedBody& tmpl, const ShapedBody& body, const BreathingTraits& traits)
    : tmpl_(tmpl), body_(body), traits_(traits) {
    const auto& P = body_.positions;
    const size_t n = P.size();
    adjacency_ = vertex_adjacency(n, tmpl.mesh.triangles);
    const Adjacency& adj = adjacency_;
    const std::vector<double> mc = region_mask(tmpl, adj, R_CHEST, 6);
    const std::vector<double> ms = region_mask(tmpl, adj, R_STOMACH, 6);
    const std::vector<Vec3> N = vertex_normals(P, tmpl.mesh.triangles);
    const BodyLandmarks& L = body_.landmarks;
    const double H = L.stature;
    const bool female = body_.params.sex == BodySex::female;
    const double fat = std::max(0.0, body_.girth);
    // Pump handle: upper anterior chest, from below the xiphoid to the sternal notch, peaking
    // between nipple and notch (higher in women: more upper rib cage breathing).
    const double pump_lo = L.rib10_y - 0.02 * H, pump_hi = L.sternal_notch_y + 0.01 * H;
    const double pump_peak = L.nipple_y + (female ? 0.02 : 0.0) * H;
    // Bucket handle: the lower ribs, around the costal margin, below the armpits.
    const double bucket_lo = L.rib10_y - 0.05 * H, bucket_hi = L.nipple_y + 0.02 * H;
    const double bucket_peak = 0.5 * (L.rib10_y + L.xiphoid_y);
    // Belly: from above the pubis to the xiphoid, peaking near the navel (lower with fat).
    const double belly_peak = L.navel_y + traits_.belly_peak * H;
    const double belly_lo = L.crotch_y + (0.05 - 0.02 * fat) * H, belly_hi = L.xiphoid_y + 0.01 * H;
    const Vec3 pump_dir = normalize(Vec3{0, 1, 1});  // as much up as out
    chest_.assign(n, {});
    stomach_.assign(n, {});
    for (size_t i = 0; i < n; ++i) {
        const Vec3& p = P[i];
        const Vec3& nv = N[i];
        const double front = smoothstep(-0.3, 0.6, nv.z);
        const double side = smoothstep(0.2, 0.8, std::fabs(nv.x));
        const double lateral_taper = std::max(0.0, 1.0 - std::pow(std::fabs(p.x) / (0.2 * H), 2));
        const double pump = bump(p.y, pump_lo, pump_peak, pump_hi) * front * lateral_taper;
        const double bucket = bump(p.y, bucket_lo, bucket_peak, bucket_hi) * side;
        const double back = bump(p.y, bucket_lo, 0.5 * (bucket_lo + pump_hi), pump_hi) * smoothstep(0.1, 0.7, -nv.z);
        Vec3 c = pump_dir * (traits_.pump * pump) + Vec3{p.x >= 0 ? 1.0 : -1.0, 0.15, 0} * ((1 - traits_.pump) * bucket) +
                 nv * (0.1 * back);
        chest_[i] = c * (0.01 * mc[i]);
        Vec3 h{nv.x, 0, nv.z};
        h = length(h) > 1e-6 ? normalize(h) : Vec3{0, 0, 1};
        const double b = bump(p.y, belly_lo, belly_peak, belly_hi) * smoothstep(-0.5, 0.3, nv.z);
        stomach_[i] = Vec3{traits_.belly_lateral * h.x, 0, std::max(h.z, 0.0)} * (0.01 * b * ms[i]);
    }
    smooth_field(adj, chest_, 4);
    smooth_field(adj, stomach_, 4);
    {
        std::vector<uint32_t> tri(tmpl.mesh.triangles.size() * 3);
        std::vector<float> rest(n * 3);
        for (size_t f = 0; f < tmpl.mesh.triangles.size(); ++f)
            for (int k = 0; k < 3; ++k) tri[f * 3 + k] = tmpl.mesh.triangles[f][k];
        for (size_t i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k) rest[i * 3 + k] = (float)tmpl.mesh.positions[i][k];
        torso_.init(tri.data(), tmpl.mesh.triangles.size(), tmpl.face_region.data(), rest.data(), n);
    }
    rest_volume_ = volume_l(P);
    rest_torso_ = torso_volumes_l(P);
    // Jacobian of (total, chest, stomach) volume change with respect to the two amplitudes, at rest.
    const double d = 0.2;
    std::vector<Vec3> q(n);
    for (int k = 0; k < 2; ++k) {
        const auto& f = k ? stomach_ : chest_;
        for (size_t i = 0; i < n; ++i) q[i] = P[i] + f[i] * d;
        const TorsoVolumes t = torso_volumes_l(q);
        jacobian_[0 + k] = (volume_l(q) - rest_volume_) / d;
        jacobian_[2 + k] = (t.chest_l - rest_torso_.chest_l) / d;
        jacobian_[4 + k] = (t.stomach_l - rest_torso_.stomach_l) / d;
    }
}

double Breather::volume_l(const std::vector<Vec3>& p) const { return mesh_volume(p, tmpl_.mesh.triangles) * 1000.0; }

TorsoVolumes Breather::torso_volumes_l(const std::vector<Vec3>& p) const {
    std::vector<double> x(p.size() * 3);
    for (size_t i = 0; i < p.size(); ++i) x[i * 3] = p[i].x, x[i * 3 + 1] = p[i].y, x[i * 3 + 2] = p[i].z;
    return torso_.volumes_l(x.data());
}

void Breather::pose_and_noise(const BreathTarget& target, BreathingPose& pose, std::vector<Vec3>& noise) const {
    const BreathingTraits& t = traits_;
    const double v = target.v_l;
    const double fill = std::clamp(v / t.ic_l, 0.0, 1.0);
    if (target.pose) {
        pose.spine_extension_deg = t.kyphosis_range_deg * v / t.vital_capacity_l;
        pose.shoulder_rise_m = t.shoulder_rise_m * fill * fill;
        pose.rock_deg = t.rock_deg_per_l * v;
    }
    noise.clear();
    for (auto& d : pose.drift_deg) d = {0, 0, 0};
    if (target.seed == 0) return;
    Rng rng(target.seed);
    for (int j = 0; j < JOINT_COUNT; ++j)
        for (int a = 0; a < 3; ++a) pose.drift_deg[j][a] = rng.normal(0, t.drift_deg * kDriftScale[j]);
    const size_t n = body_.positions.size();
    noise.resize(n);
    for (auto& e : noise) e = {rng.normal(), rng.normal(), rng.normal()};
    // Registration error is correlated over neighbouring vertices (a registered template is
    // fitted with a smoothness prior): smooth over a few centimetres (16 rounds, about 5 cm on
    // the default template), then scale to RMS. Per-vertex white noise would be rough in the
    // gradient domain learn works in, tens of times rougher than any breathing.
    smooth_field(adjacency_, noise, 16);
    double ss = 0;
    for (const Vec3& e : noise) ss += dot(e, e);
    const double scale = ss > 0 ? t.noise_mm * 0.001 / std::sqrt(ss / double(n)) : 0.0;
    for (Vec3& e : noise) e *= scale;
}

void Breather::apply(double ac, double as, const BreathingPose& pose, const std::vector<Vec3>& noise,
                     std::vector<Vec3>& out) const {
    const auto& J = body_.joints;
    std::array<Rigid, JOINT_COUNT> G;
    // Thoracic extension, mostly in the lower thoracic segments: a backward rotation (about -X).
    // The kyphosis (Cobb) angle change is shared with the lumbar and cervical curves; half of it
    // shows as trunk tilt (est), and the neck takes most of that back to keep the gaze level.
    const double ext = 0.5 * pose.spine_extension_deg;
    const double ext_share[JOINT_COUNT] = {0, 0, 0.45, 0.35, 0.20, -0.8};
    // Rocking about the ankles (backwards with inspiration).
    const Vec3 ankle_mid = (J[J_L_ANKLE] + J[J_R_ANKLE]) * 0.5;
    Rigid rock;
    rock.r = detail::rotation({1, 0, 0}, -pose.rock_deg * kDeg);
    rock.t = ankle_mid - rock.r * ankle_mid;
    for (int j = 0; j < JOINT_COUNT; ++j) {
        Mat3 r = euler_xyz(pose.drift_deg[j]);
        if (j <= J_NECK && ext_share[j] != 0) r = detail::rotation({1, 0, 0}, -ext * ext_share[j] * kDeg) * r;
        Rigid local;
        local.r = r;
        local.t = J[j] - r * J[j];
        if (j == J_L_CLAVICLE || j == J_R_CLAVICLE) local.t += Vec3{0, pose.shoulder_rise_m, 0};
        const int p = joint_parent(j);
        G[j] = (p < 0 ? rock : G[p]) * local;
    }
    const auto& P = body_.positions;
    out.resize(P.size());
    for (size_t i = 0; i < P.size(); ++i) {
        const Vec3 q = P[i] + chest_[i] * ac + stomach_[i] * as;
        Vec3 o{0, 0, 0};
        for (int k = 0; k < SkinWeights::kMax; ++k) {
            const float w = tmpl_.skin.weights[i][k];
            if (w > 0) o += G[tmpl_.skin.joints[i][k]].apply(q) * double(w);
        }
        out[i] = noise.empty() ? o : o + noise[i];
    }
}

BreathScan Breather::breathe(const BreathTarget& target) const {
    BreathScan scan;
    std::vector<Vec3> noise;
    pose_and_noise(target, scan.pose, noise);
    // Two conditions: dV = v and dC - s (dC + dS) = 0 (chest share s, template_mesh.hpp).
    const double s = target.s, want_total = target.v_l;
    const double a = jacobian_[0], b = jacobian_[1];
    const double c = jacobian_[2] - s * (jacobian_[2] + jacobian_[4]), d = jacobian_[3] - s * (jacobian_[3] + jacobian_[5]);
    const double det = a * d - b * c;
    auto solve = [&](double r0, double r1, double& x0, double& x1) {
        x0 = (d * r0 - b * r1) / det;
        x1 = (-c * r0 + a * r1) / det;
    };
    double ac = 0, as = 0;
    solve(want_total, 0.0, ac, as);
    const double tol = 2e-4 * std::fabs(want_total) + 1e-5;
    for (int it = 0; it < 20; ++it) {
        apply(ac, as, scan.pose, noise, scan.positions);
        scan.volume_change_l = volume_l(scan.positions) - rest_volume_;
        const TorsoVolumes t = torso_volumes_l(scan.positions);
        scan.chest_change_l = t.chest_l - rest_torso_.chest_l;
        scan.stomach_change_l = t.stomach_l - rest_torso_.stomach_l;
        scan.chest_share = chest_share(rest_torso_, t);
        scan.iterations = it + 1;
        const double e0 = scan.volume_change_l - want_total;
        const double e1 = scan.chest_change_l - s * (scan.chest_change_l + scan.stomach_change_l);
        if (std::fabs(e0) < tol && std::fabs(e1) < tol) break;
        double d0, d1;
        solve(e0, e1, d0, d1);
        ac -= d0;
        as -= d1;
    }
    scan.chest_amplitude = ac;
    scan.stomach_amplitude = as;
    return scan;
}

}  // namespace pneuma::baker
