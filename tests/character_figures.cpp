// Figures of a bake measured on the character's own mesh (character_figures.hpp).
#include "character_figures.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include "pneuma/baker/io.hpp"
#include "pneuma/pneuma.h"
#include "surface_measure.hpp"

namespace pneuma::test {

using namespace pneuma::baker;

namespace {

constexpr float kS[] = {0.1f, 0.35f, 0.6f, 0.85f};
constexpr float kV[] = {-0.7f, 0.4f, 1.3f, 2.6f};

// The runtime's deltas (normalised frame, metres), exactly as an engine evaluates them.
struct Runtime {
    AlignedBytes bytes;
    pn_baked b{};
    bool ok = false;
    explicit Runtime(const std::vector<uint8_t>& pnb) : bytes(pnb.data(), pnb.size()) {
        ok = pn_baked_load(bytes.data(), bytes.size(), &b) == PN_OK;
    }
    std::vector<float> delta(float s, float v) const {
        const uint32_t M = pn_baked_basis_count(&b), N = pn_baked_vertex_count(&b);
        std::vector<float> w(M + 1), d(size_t(N) * 3, 0.f);
        pn_weights(&b, s, v, w.data(), M + 1);
        pn_eval_job job{};
        job.baked = &b, job.weights = w.data(), job.k = M, job.out = d.data(), job.out_stride = 12, job.out_count = N;
        pn_evaluate(&job);
        return d;
    }
};

// The character as the test measures it: rest positions in the file's own frame (or the
// normalised one), the body's triangles, heights and lateral positions in the true normalised
// frame, and the conversion of volumes to litres.
struct Measured {
    std::vector<float> rest;        // file frame (or normalised)
    std::vector<uint32_t> tri;      // body triangles
    std::vector<double> height;     // normalised y - lowest, metres
    std::vector<double> lateral;    // normalised x - torso centre, metres
    double H = 0;                   // height, metres
    double litres_per_unit3 = 1;    // capped_volume_l gives litres for metres
    double metres_per_unit = 1;
    bool file_frame = false;
};

Measured measured_of(const TestCharacter& tc, const Character& c) {
    Measured m;
    m.file_frame = !tc.file_xyz.empty() && tc.file_xyz.size() == c.positions.size();
    m.rest = m.file_frame ? tc.file_xyz : c.positions;
    m.metres_per_unit = m.file_frame ? 1.0 / tc.units_per_m : 1.0;
    m.litres_per_unit3 = std::pow(m.metres_per_unit, 3);
    m.tri = tc.body_triangles.empty() ? c.indices : tc.body_triangles;
    const size_t n = m.rest.size() / 3;
    std::vector<double> y(n), x(n);
    for (size_t i = 0; i < n; ++i) {
        const float* p = &m.rest[i * 3];
        if (m.file_frame) {
            const auto& R = tc.R;
            x[i] = (R[0] * p[0] + R[1] * p[1] + R[2] * p[2]) * m.metres_per_unit;
            y[i] = (R[3] * p[0] + R[4] * p[1] + R[5] * p[2]) * m.metres_per_unit;
        } else {
            x[i] = p[0], y[i] = p[1];
        }
    }
    const double lo = *std::min_element(y.begin(), y.end()), hi = *std::max_element(y.begin(), y.end());
    m.H = hi - lo;
    double xc = 0;
    size_t k = 0;
    for (size_t i = 0; i < n; ++i)
        if (y[i] - lo > 0.55 * m.H && y[i] - lo < 0.8 * m.H) xc += x[i], ++k;
    xc = k ? xc / k : 0;
    m.height.resize(n), m.lateral.resize(n);
    for (size_t i = 0; i < n; ++i) m.height[i] = y[i] - lo, m.lateral[i] = x[i] - xc;
    return m;
}

// Head, hands and feet by the shape alone: above 90.5% of the height when the character has a
// head (the mouth and up: the neck reaches the chin), below 3.5% (the foot below the ankle), and
// per side the vertices within 5% of the height of the arm's outermost point (the distal half
// of the hand, whose length is ~11% of the stature).
std::vector<uint8_t> still_parts(const Measured& m, bool has_head) {
    const size_t n = m.height.size();
    size_t left = 0, right = 0;
    for (size_t i = 0; i < n; ++i) {
        if (m.lateral[i] > m.lateral[left]) left = i;
        if (m.lateral[i] < m.lateral[right]) right = i;
    }
    auto near = [&](size_t i, size_t tip) {
        const double dl = m.lateral[i] - m.lateral[tip], dh = m.height[i] - m.height[tip];
        return dl * dl + dh * dh < 0.05 * m.H * 0.05 * m.H;
    };
    std::vector<uint8_t> s(n, 0);
    for (size_t i = 0; i < n; ++i) {
        const double h = m.height[i] / m.H;
        s[i] = (has_head && h > 0.905) || h < 0.035 || near(i, left) || near(i, right);
    }
    return s;
}

// The crotch: the lowest height (fraction of H) from which the mesh's horizontal cross-section
// near the midline (|lateral| < 12% of H) is one piece, above heights where it is two (the legs).
double crotch_height(const Measured& m) {
    const size_t T = m.tri.size() / 3;
    int below = 0;
    for (double h = 0.25; h < 0.7; h += 0.0025) {
        const double y = h * m.H;
        std::vector<std::pair<double, double>> iv;
        for (size_t t = 0; t < T; ++t) {
            const uint32_t* v = &m.tri[t * 3];
            double lo = 1e300, hi = -1e300;
            int hits = 0;
            for (int e = 0; e < 3; ++e) {
                const uint32_t a = v[e], b = v[(e + 1) % 3];
                const double ya = m.height[a], yb = m.height[b];
                if ((ya - y) * (yb - y) > 0 || ya == yb) continue;
                const double x = m.lateral[a] + (y - ya) / (yb - ya) * (m.lateral[b] - m.lateral[a]);
                lo = std::min(lo, x), hi = std::max(hi, x), ++hits;
            }
            if (hits >= 2 && hi > -0.12 * m.H && lo < 0.12 * m.H) iv.emplace_back(std::max(lo, -0.12 * m.H), std::min(hi, 0.12 * m.H));
        }
        std::sort(iv.begin(), iv.end());
        int pieces = 0;
        double end = -1e300;
        for (auto [lo, hi] : iv) {
            if (lo > end + 0.002 * m.H) ++pieces;
            end = std::max(end, hi);
        }
        if (pieces == 2) below = 1;
        if (pieces == 1 && below) return h;
    }
    return 0.45;
}

// Vertices farther than `d` from every vertex with `mask` set (a grid of d-sized cells).
std::vector<uint8_t> farther_than(const std::vector<float>& x, const std::vector<uint8_t>& mask, double d) {
    std::map<std::array<int64_t, 3>, std::vector<uint32_t>> grid;
    auto cell = [&](size_t i) {
        return std::array<int64_t, 3>{(int64_t)std::floor(x[i * 3] / d), (int64_t)std::floor(x[i * 3 + 1] / d), (int64_t)std::floor(x[i * 3 + 2] / d)};
    };
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) grid[cell(i)].push_back((uint32_t)i);
    std::vector<uint8_t> out(mask.size(), 0);
    for (size_t i = 0; i < mask.size(); ++i) {
        if (mask[i]) continue;
        const auto c = cell(i);
        bool near = false;
        for (int a = -1; a <= 1 && !near; ++a)
            for (int b = -1; b <= 1 && !near; ++b)
                for (int e = -1; e <= 1 && !near; ++e) {
                    auto it = grid.find({c[0] + a, c[1] + b, c[2] + e});
                    if (it == grid.end()) continue;
                    for (uint32_t j : it->second) {
                        double q = 0;
                        for (int k = 0; k < 3; ++k) q += (double(x[i * 3 + k]) - x[j * 3 + k]) * (double(x[i * 3 + k]) - x[j * 3 + k]);
                        if (q < d * d) {
                            near = true;
                            break;
                        }
                    }
                }
        out[i] = !near;
    }
    return out;
}

// Chest and stomach regions: the bake's labels of the character's triangles (BakeResult::
// measure_region, through measure_source_triangle), closed and measured here by the tests' own
// code. The labels themselves are checked for what the definition asks (chest above stomach,
// equal capped volumes at rest) by the tests.
struct Regions {
    WeldedSurface chest, stomach;
    double chest0 = 0, stomach0 = 0;
    double chest_low = 0, stomach_high = 0;  // lowest chest / highest stomach triangle centroid (fraction of H)
    double torso_low = 1, torso_high = 0;    // the labelled torso's lowest and highest vertex (fraction of H)
    bool labelled = false;
};

Regions torso_regions(const Measured& m, const BakeResult& r, double tol) {
    Regions g;
    const size_t T = m.tri.size() / 3;
    std::vector<uint8_t> label(T, 0);
    // measure_source_triangle indexes the character's flattened triangles; the tests' body
    // selection (TestCharacter::body_triangles) is a prefix of them (the body primitive first).
    for (size_t i = 0; i < r.measure_source_triangle.size() && i < r.measure_region.size(); ++i) {
        const int32_t t = r.measure_source_triangle[i];
        if (t >= 0 && (size_t)t < T) label[t] = r.measure_region[i];
    }
    std::vector<uint8_t> up(T, 0), dn(T, 0);
    g.chest_low = 1, g.stomach_high = 0;
    for (size_t t = 0; t < T; ++t) {
        up[t] = label[t] == kRegionChest, dn[t] = label[t] == kRegionStomach;
        double cy = 0;
        for (int k = 0; k < 3; ++k) cy += m.height[m.tri[t * 3 + k]] / 3 / m.H;
        if (up[t]) g.chest_low = std::min(g.chest_low, cy);
        if (up[t] || dn[t])
            for (int k = 0; k < 3; ++k)
                g.torso_low = std::min(g.torso_low, m.height[m.tri[t * 3 + k]] / m.H), g.torso_high = std::max(g.torso_high, m.height[m.tri[t * 3 + k]] / m.H);
        if (dn[t]) g.stomach_high = std::max(g.stomach_high, cy);
        g.labelled |= up[t] || dn[t];
    }
    g.chest = weld_surface(m.rest, m.tri, tol, up);
    g.stomach = weld_surface(m.rest, m.tri, tol, dn);
    g.chest0 = capped_volume_l(g.chest, m.rest);
    g.stomach0 = capped_volume_l(g.stomach, m.rest);
    return g;
}

void fill_figures(const BakeResult& r, const Character& c, const TestCharacter& tc, CharacterFigures& f) {
    const Runtime rt(r.pnb);
    if (!rt.ok) {
        f.error = "the written asset does not load";
        return;
    }
    const Measured m = measured_of(tc, c);
    const double tol = 1e-4 * m.H / m.metres_per_unit;  // the same points as the bake welds: seams, Draco quantization
    const WeldedSurface body = weld_surface(m.rest, m.tri, tol);
    const double L = m.litres_per_unit3;
    f.height_m = m.H;
    f.rest_volume_l = capped_volume_l(body, m.rest) * L;
    f.shape_volume_l = tc.shape_triangles.empty() ? f.rest_volume_l : capped_volume_l(weld_surface(m.rest, tc.shape_triangles, tol), m.rest) * L;
    auto file_delta = [&](float s, float v) {
        std::vector<float> d = rt.delta(s, v);
        return m.file_frame ? to_file_frame(tc, d) : d;
    };
    const float vv[3] = {1.f, 2.f, 3.f};
    for (int i = 0; i < 3; ++i) f.dv_at[i] = capped_volume_l(body, displaced(m.rest, file_delta(0.5f, vv[i]))) * L - f.rest_volume_l;
    const Regions reg = torso_regions(m, r, tol);
    f.region_volume_ratio = reg.stomach0 != 0 ? reg.chest0 / reg.stomach0 : 0;
    f.region_overlap = reg.stomach_high - reg.chest_low;
    const std::vector<uint8_t> still = still_parts(m, tc.has_head);
    for (float s : kS)
        for (float v : kV) {
            const std::vector<float> d = file_delta(s, v);
            const std::vector<float> x = displaced(m.rest, d);
            const double dv = capped_volume_l(body, x) * L - f.rest_volume_l;
            f.max_volume_error = std::max(f.max_volume_error, std::fabs(dv - v) / std::max(std::fabs((double)v), 0.5));
            if (std::fabs(v) >= 0.5f) {
                const double dc = capped_volume_l(reg.chest, x) - reg.chest0, ds = capped_volume_l(reg.stomach, x) - reg.stomach0;
                f.max_share_error = std::max(f.max_share_error, std::fabs(dc / (dc + ds) - s));
            }
            const std::vector<double> len = lengths(d);
            for (size_t i = 0; i < len.size(); ++i)
                if (still[i] && len[i] * m.metres_per_unit * 1e3 > f.max_still_mm) {
                    f.max_still_mm = len[i] * m.metres_per_unit * 1e3;
                    if (std::getenv("PNEUMA_FIGURES_VERBOSE"))
                        std::fprintf(stderr, "  still max %.3f mm at h %.3f lateral %.3f class %d\n", f.max_still_mm, m.height[i] / m.H,
                                     m.lateral[i] / m.H, i < r.vertex_class.size() ? r.vertex_class[i] : -1);
                }
        }
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&rt.b, &smin, &smax, &vmin, &vmax);
    const float vtop = std::min(3.f, vmax);
    // Legs below the crotch (the tests' own slicing), above 10% of the height, not the hands.
    f.crotch = crotch_height(m);
    std::vector<uint8_t> legs(m.height.size());
    for (size_t i = 0; i < legs.size(); ++i)
        legs[i] = !still[i] && m.height[i] > 0.1 * m.H && m.height[i] < (f.crotch - 0.02) * m.H && std::fabs(m.lateral[i]) < 0.15 * m.H;
    // Outside the torso, neck and shoulders: the bake's non-torso classes farther than 3% of
    // the height from its torso class (the band where the arms and thighs meet the torso
    // moves with it).
    std::vector<uint8_t> torso_mask(m.height.size(), 0);
    for (size_t i = 0; i < torso_mask.size() && i < r.vertex_class.size(); ++i) torso_mask[i] = r.vertex_class[i] == (uint8_t)BodyClass::Torso;
    std::vector<float> metric = m.rest;
    for (float& v : metric) v = (float)(v * m.metres_per_unit);
    const std::vector<uint8_t> outside_mask = farther_than(metric, torso_mask, 0.03 * m.H);
    // Torso span: the bake's labelled chest and stomach, bottom to top.
    for (int type = 0; type < 2; ++type) {
        std::vector<double> len = lengths(file_delta(type ? 0.f : 1.f, vtop));
        for (double& x : len) x *= m.metres_per_unit * 1e3;
        double wsum = 0, hsum = 0, torso = 0, outside = 0;
        for (size_t i = 0; i < len.size(); ++i) {
            wsum += len[i], hsum += len[i] * m.height[i];
            if (torso_mask[i]) torso = std::max(torso, len[i]);
            if (outside_mask[i] && len[i] > outside) {
                outside = len[i];
                if (std::getenv("PNEUMA_FIGURES_VERBOSE"))
                    std::fprintf(stderr, "  outside (s=%d) %.2f mm at h %.3f lateral %.3f class %d\n", 1 - type, len[i], m.height[i] / m.H,
                                 m.lateral[i] / m.H, r.vertex_class[i]);
            }
        }
        const double c = wsum > 0 ? hsum / wsum : 0;
        // The measure: the displacement-weighted height as a fraction of the body's
        // height (the character scaled to the template's height), from the tests' own heights,
        // independent of the bake's labels.
        (type ? f.stomach_centroid : f.chest_centroid) = c / m.H;
        if (type == 0) {
            f.legs_p95_mm = quantile(len, legs, 0.95);
            f.torso_max_mm = torso;
        }
        f.outside_ratio = std::max(f.outside_ratio, torso > 0 ? outside / torso : 0.0);
    }
}

// Bakes c, times the bake and copies what the report claims into f. False (f.error set) when
// the bake refuses.
bool bake_timed(const BreathingModelView& model, const Character& c, const BakeOptions& options, BakeResult& r, CharacterFigures& f) {
    const auto t0 = std::chrono::steady_clock::now();
    if (Status s = bake_character(model, c, options, {}, r); !s) {
        f.error = s.message();
        return false;
    }
    f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    f.path_kind = r.report.path;
    f.measurement = r.report.measurement;
    f.report_volume_error = r.report.max_volume_error;
    f.report_share_error = r.report.max_chest_share_error;
    f.calibration_scale_min = r.report.calibration_scale_min, f.calibration_scale_max = r.report.calibration_scale_max;
    return true;
}

}  // namespace

CharacterFigures measure_character(const BreathingModelView& model, const TestCharacter& tc, const BakeOptions& options, BakeResult* result) {
    CharacterFigures f;
    f.name = tc.name;
    Character c;
    if (Status s = import_character(tc.path, {}, c); !s) {
        f.error = s.message();
        return f;
    }
    BakeResult r;
    if (!bake_timed(model, c, options, r, f)) return f;
    if (!r.fitted_template.empty()) {
        const WeldedSurface proxy = weld_surface(r.fitted_template, model.triangles, 0.0);
        f.proxy_volume_l = capped_volume_l(proxy, r.fitted_template);
    }
    fill_figures(r, c, tc, f);
    if (result) *result = std::move(r);
    return f;
}

CharacterFigures measure_template(const BreathingModelView& model, const BakeOptions& options) {
    TestCharacter tc;
    tc.name = "default body (template topology)";
    const Character c = character_from_vertices("default body", model.vertices, model.triangles);
    CharacterFigures f;
    f.name = tc.name;
    BakeResult r;
    if (!bake_timed(model, c, options, r, f)) return f;
    fill_figures(r, c, tc, f);
    return f;
}

std::string figures_table(const std::vector<CharacterFigures>& rows) {
    std::string s =
        "| character | path | rest volume | ΔV at v = 1 / 2 / 3 L | volume error | chest share error | head, hands, feet | "
        "legs p95 | torso max | outside torso / torso max | centroid chest / stomach (of H) | fitted proxy volume | report claims | "
        "calibration scale | bake |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    char b[1024];
    for (const CharacterFigures& f : rows) {
        if (!f.error.empty()) {
            s += "| " + f.name + " | refused: " + f.error + " |||||||||||||\n";
            continue;
        }
        std::snprintf(b, sizeof b,
                      "| %s | %s | %.1f L | %.2f / %.2f / %.2f L | %.1f%% | %.3f (%.3f, %+.3f) | %.3f mm | %.2f mm | %.1f mm | %.0f%% | %.3f / %.3f | %s | "
                      "%.2f%%, %.3f (%s) | %.2f-%.2f | %.1f s |\n",
                      f.name.c_str(), f.path_kind.c_str(), f.rest_volume_l, f.dv_at[0], f.dv_at[1], f.dv_at[2], f.max_volume_error * 100,
                      f.max_share_error, f.region_volume_ratio, f.region_overlap, f.max_still_mm, f.legs_p95_mm, f.torso_max_mm, f.outside_ratio * 100, f.chest_centroid,
                      f.stomach_centroid,
                      f.proxy_volume_l > 0 ? (std::to_string((int)std::lround(f.proxy_volume_l * 10) / 10.0).substr(0, 5) + " L").c_str() : "–",
                      f.report_volume_error * 100, f.report_share_error, f.measurement.c_str(), f.calibration_scale_min,
                      f.calibration_scale_max, f.seconds);
        s += b;
    }
    return s;
}

}  // namespace pneuma::test
