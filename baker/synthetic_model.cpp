// A procedural humanoid with three synthetic breathing components (bake.hpp), for tests and
// samples until a learned model is available. Not anatomy: closed tubes for the torso, head,
// limbs, hands and feet, with smooth analytic displacement fields on the torso.
#include <algorithm>
#include <cmath>

#include "pneuma/baker/bake.hpp"

namespace pneuma::baker {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Builder {
    BreathingModelView& m;
    std::vector<std::array<float, 3>> torso_normal;  // horizontal outward normal (torso vertices)
    std::vector<bool> is_torso;

    uint8_t part(const std::string& n) {
        for (size_t i = 0; i < m.part_names.size(); ++i)
            if (m.part_names[i] == n) return (uint8_t)i;
        m.part_names.push_back(n);
        return (uint8_t)(m.part_names.size() - 1);
    }
    // A closed tube: centre c(t), frame (u, w), radii (ru(t), rw(t)), t in [0, 1], with flat caps.
    // `part_of(t)` names the part of each ring band; `torso` records analytic normals.
    template <class C, class R, class P>
    void tube(uint32_t rings, uint32_t seg, C centre, std::array<double, 3> u, std::array<double, 3> w, R radii, P part_of,
              bool torso) {
        const uint32_t base = (uint32_t)(m.vertices.size() / 3);
        const size_t first_tri = m.triangles.size();
        for (uint32_t i = 0; i < rings; ++i) {
            const double t = (double)i / (rings - 1);
            const std::array<double, 3> c = centre(t);
            const auto [ru, rw] = radii(t);
            for (uint32_t j = 0; j < seg; ++j) {
                const double a = 2 * kPi * j / seg;
                for (int k = 0; k < 3; ++k) m.vertices.push_back((float)(c[k] + ru * std::cos(a) * u[k] + rw * std::sin(a) * w[k]));
                // ellipse normal in the (u, w) plane
                double nu = std::cos(a) / std::max(ru, 1e-6), nw = std::sin(a) / std::max(rw, 1e-6);
                const double l = std::hypot(nu, nw);
                std::array<float, 3> n;
                for (int k = 0; k < 3; ++k) n[k] = (float)((nu * u[k] + nw * w[k]) / l);
                torso_normal.push_back(n);
                is_torso.push_back(torso);
            }
        }
        const uint32_t pole0 = (uint32_t)(m.vertices.size() / 3);
        for (double t : {0.0, 1.0}) {
            const auto c = centre(t);
            for (int k = 0; k < 3; ++k) m.vertices.push_back((float)c[k]);
            torso_normal.push_back({0, 0, 0});
            is_torso.push_back(torso);
        }
        auto add = [&](uint32_t a, uint32_t b, uint32_t c, double t) {
            m.triangles.insert(m.triangles.end(), {a, b, c});
            m.part.push_back(part(part_of(t)));
            m.region.push_back(kRegionNone);
        };
        for (uint32_t i = 0; i + 1 < rings; ++i) {
            const double t = (i + 0.5) / (rings - 1);
            for (uint32_t j = 0; j < seg; ++j) {
                const uint32_t a = base + i * seg + j, b = base + i * seg + (j + 1) % seg;
                const uint32_t c = a + seg, d = b + seg;
                add(a, c, b, t);
                add(b, c, d, t);
            }
        }
        for (uint32_t j = 0; j < seg; ++j) {
            add(pole0, base + j, base + (j + 1) % seg, 0.0);
            add(pole0 + 1, base + (rings - 1) * seg + (j + 1) % seg, base + (rings - 1) * seg + j, 1.0);
        }
        // Outward orientation for this tube (mirrored frames flip the winding).
        const std::vector<uint32_t> mine(m.triangles.begin() + first_tri, m.triangles.end());
        if (triangle_mesh_volume_l(m.vertices, mine) < 0)
            for (size_t t = first_tri; t < m.triangles.size(); t += 3) std::swap(m.triangles[t + 1], m.triangles[t + 2]);
    }
};

double window(double y, double lo, double hi) {
    if (y <= lo || y >= hi) return 0;
    const double s = std::sin(kPi * (y - lo) / (hi - lo));
    return s * s;
}

double lerp_profile(const std::vector<std::pair<double, double>>& k, double t) {
    if (t <= k.front().first) return k.front().second;
    for (size_t i = 1; i < k.size(); ++i)
        if (t <= k[i].first) {
            const double a = (t - k[i - 1].first) / (k[i].first - k[i - 1].first);
            const double s = 0.5 - 0.5 * std::cos(kPi * a);  // smooth between keys
            return k[i - 1].second + s * (k[i].second - k[i - 1].second);
        }
    return k.back().second;
}

}  // namespace

BreathingModelView make_synthetic_model(const SyntheticModelOptions& o) {
    BreathingModelView m;
    m.name = "synthetic";
    m.provenance = "pneuma synthetic breathing model (procedural humanoid, analytic fields; not learned)";
    Builder b{m, {}, {}};
    const uint32_t S = std::max(8u, o.segments);
    const double sx = o.torso_scale_x, sz = o.torso_scale_z;
    // Torso: y 0.90 .. 1.52, elliptical sections.
    const std::vector<std::pair<double, double>> rx = {{0, 0.15}, {0.15, 0.17}, {0.4, 0.14}, {0.7, 0.16}, {0.88, 0.17}, {1, 0.07}};
    const std::vector<std::pair<double, double>> rz = {{0, 0.10}, {0.15, 0.11}, {0.4, 0.10}, {0.7, 0.115}, {0.88, 0.10}, {1, 0.06}};
    const double y0 = 0.90, y1 = 1.52;
    b.tube(std::max(12u, S * 3 / 2), S, [&](double t) { return std::array<double, 3>{0, y0 + t * (y1 - y0), 0}; },
           {1, 0, 0}, {0, 0, 1}, [&](double t) { return std::pair{sx * lerp_profile(rx, t), sz * lerp_profile(rz, t)}; },
           [&](double t) {
               const double y = y0 + t * (y1 - y0);
               return y < 1.02 ? "pelvis" : y < 1.22 ? "stomach" : y < 1.46 ? "chest" : "neck";
           },
           true);
    // Head.
    b.tube(std::max(8u, S / 2), S, [&](double t) { return std::array<double, 3>{0, 1.53 + 0.24 * t, 0.01}; }, {1, 0, 0}, {0, 0, 1},
           [&](double t) {
               const double r = 0.1 * std::sqrt(std::max(0.05, std::sin(kPi * (0.08 + 0.84 * t))));
               return std::pair{r * 0.85, r};
           },
           [](double) { return "head"; }, false);
    const double down = o.arm_down_deg * kPi / 180.0;
    for (int side : {1, -1}) {
        const std::string sfx = side > 0 ? "_l" : "_r";
        // Arm from the shoulder (x = 0.19, y = 1.43) outwards, rotated down by arm_down_deg.
        const std::array<double, 3> dir{side * std::cos(down), -std::sin(down), 0};
        const std::array<double, 3> wv{0, 0, 1}, uv{std::sin(down) * side, std::cos(down), 0};
        const double ax = side * 0.19 * sx, ay = 1.43;
        auto along = [&](double d) { return std::array<double, 3>{ax + dir[0] * d, ay + dir[1] * d, dir[2] * d}; };
        b.tube(std::max(8u, S / 2), std::max(8u, S / 2), [&](double t) { return along(0.02 + 0.56 * t); }, uv, wv,
               [&](double t) { const double r = 0.05 - 0.015 * t; return std::pair{r, r}; },
               [&](double t) { return std::string(t < 0.5 ? "upper_arm" : "forearm") + sfx; }, false);
        b.tube(6, std::max(8u, S / 3), [&](double t) { return along(0.60 + 0.16 * t); }, uv, wv,
               [&](double t) { return std::pair{0.02 * (1 - 0.3 * t), 0.045 * (1 - 0.3 * t)}; },
               [&](double) { return "hand" + sfx; }, false);
        // Leg.
        const double lx = side * 0.085 * sx;
        b.tube(std::max(10u, S), std::max(8u, S / 2), [&](double t) { return std::array<double, 3>{lx, 0.95 - 0.87 * t, 0}; }, {1, 0, 0},
               {0, 0, 1}, [&](double t) { const double r = 0.075 - 0.035 * t; return std::pair{r, r}; },
               [&](double t) { return std::string(t < 0.5 ? "thigh" : "shin") + sfx; }, false);
        b.tube(6, std::max(8u, S / 3), [&](double t) { return std::array<double, 3>{lx, 0.04, -0.05 + 0.25 * t}; }, {1, 0, 0},
               {0, 1, 0}, [&](double) { return std::pair{0.045, 0.035}; }, [&](double) { return "foot" + sfx; }, false);
    }

    const size_t V = m.vertices.size() / 3, T = m.triangles.size() / 3;
    // Regions: torso triangles by height.
    for (size_t t = 0; t < T; ++t) {
        const std::string& pn = m.part_names[m.part[t]];
        if (pn != "stomach" && pn != "chest" && pn != "pelvis" && pn != "neck") continue;
        double y = 0;
        for (int k = 0; k < 3; ++k) y += m.vertices[size_t(m.triangles[t * 3 + k]) * 3 + 1] / 3.0;
        m.region[t] = (y >= 1.20 && y < 1.47) ? kRegionChest : (y >= 0.97 && y < 1.20) ? kRegionStomach : kRegionNone;
    }
    for (size_t t = 0; t < T; ++t)
        if (m.part_names[m.part[t]].rfind("foot", 0) == 0)
            for (int k = 0; k < 3; ++k) m.anchor.push_back(m.triangles[t * 3 + k]);
    std::sort(m.anchor.begin(), m.anchor.end());
    m.anchor.erase(std::unique(m.anchor.begin(), m.anchor.end()), m.anchor.end());

    // Fields (metres per unit weight), torso vertices only, vanishing at the torso's ends.
    m.basis_count = 3;
    m.displacement.assign(3, std::vector<float>(V * 3, 0.f));
    for (size_t v = 0; v < V; ++v) {
        if (!b.is_torso[v]) continue;
        const float* p = &m.vertices[v * 3];
        const auto& n = b.torso_normal[v];
        const double y = p[1], front = std::max(0.0, (double)n[2]);
        const double wc = window(y, 1.14, 1.44), ws = window(y, 0.95, 1.27), wr = window(y, 1.08, 1.32);
        float* u0 = &m.displacement[0][v * 3];
        float* u1 = &m.displacement[1][v * 3];
        float* u2 = &m.displacement[2][v * 3];
        const double a0 = 0.0085 * wc * (0.3 + 0.7 * front);
        u0[0] = (float)(a0 * n[0]), u0[1] = (float)(0.0025 * wc), u0[2] = (float)(a0 * n[2]);
        const double a1 = 0.02 * ws * (0.25 + 0.75 * front * front);
        u1[0] = (float)(0.3 * a1 * n[0]), u1[2] = (float)(a1 * std::max(0.0, (double)n[2]) + 0.15 * a1 * n[2]);
        const double a2 = 0.006 * wr * std::fabs(n[0]);
        u2[0] = (float)(a2 * n[0]), u2[2] = (float)(a2 * n[2] * 0.3);
    }
    // Scale each field to about 1 L of volume change per unit weight (central difference).
    for (uint32_t c = 0; c < 3; ++c) {
        std::vector<float> a = m.vertices, bb = m.vertices;
        for (size_t i = 0; i < a.size(); ++i) a[i] += 0.01f * m.displacement[c][i], bb[i] -= 0.01f * m.displacement[c][i];
        const double dv = (triangle_mesh_volume_l(a, m.triangles) - triangle_mesh_volume_l(bb, m.triangles)) / 0.02;
        const float k = dv > 1e-9 ? (float)(1.0 / dv) : 1.f;
        for (float& x : m.displacement[c]) x *= k;
    }
    // G_m: per-triangle gradient of U_m (in-plane exact, zero along the normal).
    m.gradients.assign(3, std::vector<float>(T * 9, 0.f));
    for (size_t t = 0; t < T; ++t) {
        const uint32_t* tr = &m.triangles[t * 3];
        double e1[3], e2[3], nn[3];
        for (int k = 0; k < 3; ++k) {
            e1[k] = m.vertices[tr[1] * 3 + k] - m.vertices[tr[0] * 3 + k];
            e2[k] = m.vertices[tr[2] * 3 + k] - m.vertices[tr[0] * 3 + k];
        }
        nn[0] = e1[1] * e2[2] - e1[2] * e2[1], nn[1] = e1[2] * e2[0] - e1[0] * e2[2], nn[2] = e1[0] * e2[1] - e1[1] * e2[0];
        const double nl = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
        if (!(nl > 1e-14)) continue;
        for (double& x : nn) x /= std::sqrt(nl);  // scale comparable to the edges
        // E = [e1 e2 n] (columns); G = D E^-1 with D = [du1 du2 0].
        const double E[9] = {e1[0], e2[0], nn[0], e1[1], e2[1], nn[1], e1[2], e2[2], nn[2]};  // row-major
        const double det = E[0] * (E[4] * E[8] - E[5] * E[7]) - E[1] * (E[3] * E[8] - E[5] * E[6]) + E[2] * (E[3] * E[7] - E[4] * E[6]);
        double Ei[9];
        Ei[0] = (E[4] * E[8] - E[5] * E[7]) / det, Ei[1] = (E[2] * E[7] - E[1] * E[8]) / det, Ei[2] = (E[1] * E[5] - E[2] * E[4]) / det;
        Ei[3] = (E[5] * E[6] - E[3] * E[8]) / det, Ei[4] = (E[0] * E[8] - E[2] * E[6]) / det, Ei[5] = (E[2] * E[3] - E[0] * E[5]) / det;
        Ei[6] = (E[3] * E[7] - E[4] * E[6]) / det, Ei[7] = (E[1] * E[6] - E[0] * E[7]) / det, Ei[8] = (E[0] * E[4] - E[1] * E[3]) / det;
        for (uint32_t c = 0; c < 3; ++c) {
            const float* U = m.displacement[c].data();
            double D[9];  // row-major, columns du1 du2 0
            for (int r = 0; r < 3; ++r) {
                D[r * 3 + 0] = U[tr[1] * 3 + r] - U[tr[0] * 3 + r];
                D[r * 3 + 1] = U[tr[2] * 3 + r] - U[tr[0] * 3 + r];
                D[r * 3 + 2] = 0;
            }
            for (int r = 0; r < 3; ++r)
                for (int cc = 0; cc < 3; ++cc) {
                    double s = 0;
                    for (int k = 0; k < 3; ++k) s += D[r * 3 + k] * Ei[k * 3 + cc];
                    m.gradients[c][t * 9 + r * 3 + cc] = (float)s;
                }
        }
    }
    // Weights: chest for s -> 1, belly for s -> 0, rib flare at mixed breathing. Deliberately
    // not calibrated (the bake calibrates).
    m.s_knots = 5;
    m.table.assign(size_t(m.s_knots) * 3 * 2, 0.f);
    for (uint32_t k = 0; k < m.s_knots; ++k) {
        const double s = (double)k / (m.s_knots - 1);
        m.table[(k * 3 + 0) * 2 + 1] = (float)(1.1 * s);
        m.table[(k * 3 + 1) * 2 + 1] = (float)(0.9 * (1 - s));
        m.table[(k * 3 + 2) * 2 + 1] = (float)(0.6 * (0.5 - std::fabs(s - 0.5)));
    }
    m.rest_volume_l = (float)triangle_mesh_volume_l(m.vertices, m.triangles);
    if (o.pose) {
        auto joint = [&](const char* name, std::array<float, 3> slope) {
            RawPoseJoint j;
            j.name = name;
            for (int g = 0; g < 2; ++g) j.coef[g][1] = slope;
            m.pose.push_back(j);
        };
        joint("spine", {-0.004f, 0, 0});
        joint("chest", {-0.006f, 0, 0});
        joint("neck", {0.005f, 0, 0});
        joint("shoulder_l", {0, 0, 0.008f});
        joint("shoulder_r", {0, 0, -0.008f});
    }
    return m;
}

Character character_from_vertices(const std::string& name, const std::vector<float>& x, const std::vector<uint32_t>& tri) {
    Character c;
    c.source = name;
    c.format = CharacterFormat::Obj;
    const uint32_t N = (uint32_t)(x.size() / 3);
    c.positions = x;
    c.source_positions = x;
    c.indices = tri;
    c.normals.assign(x.size(), 0.f);
    for (size_t t = 0; t + 2 < tri.size(); t += 3) {
        const float *a = &x[tri[t] * 3], *b = &x[tri[t + 1] * 3], *d = &x[tri[t + 2] * 3];
        const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; ++k)
            for (int q = 0; q < 3; ++q) c.normals[tri[t + k] * 3 + q] += n[q];
    }
    for (uint32_t v = 0; v < N; ++v) {
        float* n = &c.normals[v * 3];
        const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
        else n[1] = 1;
    }
    c.source_normals = c.normals;
    c.texcoords.assign(size_t(N) * 2, 0.f);
    c.joints.assign(size_t(N) * 4, 0);
    c.weights.assign(size_t(N) * 4, 0.f);
    c.to_normalised.resize(size_t(N) * 9);
    for (uint32_t v = 0; v < N; ++v)
        for (int k = 0; k < 9; ++k) c.to_normalised[size_t(v) * 9 + k] = (k % 4 == 0) ? 1.f : 0.f;
    CharacterPrimitive p;
    p.name = name;
    p.vertex_count = N;
    p.index_count = (uint32_t)tri.size();
    p.has_normals = true;
    c.primitives.push_back(p);
    float lo = INFINITY, hi = -INFINITY;
    for (uint32_t v = 0; v < N; ++v) lo = std::min(lo, x[v * 3 + 1]), hi = std::max(hi, x[v * 3 + 1]);
    c.height_m = hi - lo;
    return c;
}

}  // namespace pneuma::baker
