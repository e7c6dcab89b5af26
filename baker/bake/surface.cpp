// The measurement surface: what the calibration and the report measure volume and chest share
// on. The exact path measures the character itself (the template's topology, closed). The
// transfer path measures the character's own body: coincident vertices welded (UV seams, split
// primitives), the body told apart from clothes and accessories (the connected part that
// encloses the most volume; other parts are listed and left out), its openings (neck, wrists,
// waist) capped by fans from their centroids, and its torso split into a chest and a stomach
// region of equal capped volume (the template's rule, paper sec. 3.1) by a horizontal plane.
// Where the body cannot be closed (openings too large, not consistently oriented, no volume)
// the fitted template stands in, and the notes say why.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <unordered_map>

#include "closest_point.hpp"
#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

// Below this many torso vertices a character is too coarse for breathing to take its shape
// (RiggedFigure's box torso has 26; CesiumMan's 140 to 500, depending on how much of it the
// model's template labels torso: a small test template labels less).
constexpr size_t kCoarseTorsoVertices = 100;
// A body whose openings' caps would cover more than this share of its surface is not closed
// (a neck opening is about 0.6% of a body's area, the two wrists and a waist cut about 1.5%).
constexpr double kMaxCapShare = 0.03;

uint32_t find(std::vector<uint32_t>& p, uint32_t a) {
    while (p[a] != a) a = p[a] = p[p[a]];
    return a;
}

// Welds vertices closer than `tol` (grid hashing; the lowest index at a point represents it).
std::vector<uint32_t> weld_by_tolerance(const std::vector<float>& x, double tol) {
    const size_t n = x.size() / 3;
    std::vector<uint32_t> rep(n);
    std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
    auto key = [](int64_t a, int64_t b, int64_t c) { return (uint64_t)(a * 73856093) ^ (uint64_t)(b * 19349663) ^ (uint64_t)(c * 83492791); };
    const double inv = 1.0 / tol;
    for (uint32_t v = 0; v < n; ++v) {
        const int64_t c[3] = {(int64_t)std::floor(x[v * 3] * inv), (int64_t)std::floor(x[v * 3 + 1] * inv), (int64_t)std::floor(x[v * 3 + 2] * inv)};
        uint32_t found = v;
        for (int i = -1; i <= 1 && found == v; ++i)
            for (int j = -1; j <= 1 && found == v; ++j)
                for (int k = -1; k <= 1 && found == v; ++k) {
                    auto it = grid.find(key(c[0] + i, c[1] + j, c[2] + k));
                    if (it == grid.end()) continue;
                    for (uint32_t w : it->second) {
                        double d2 = 0;
                        for (int q = 0; q < 3; ++q) d2 += double(x[v * 3 + q] - x[w * 3 + q]) * (x[v * 3 + q] - x[w * 3 + q]);
                        if (d2 <= tol * tol) {
                            found = w;
                            break;
                        }
                    }
                }
        rep[v] = found;
        if (found == v) grid[key(c[0], c[1], c[2])].push_back(v);
    }
    return rep;
}

// One connected part of the welded character.
using Part = BodyPart;

// Boundary loops, cap area (fans from the loop centroids) and orientation faults of a part.
void analyse_part(const std::vector<float>& x, Part& p) {
    std::map<std::pair<uint32_t, uint32_t>, int> count;
    for (size_t t = 0; t < p.tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) ++count[{p.tri[t + k], p.tri[t + (k + 1) % 3]}];
    std::vector<std::pair<uint32_t, uint32_t>> open;
    for (const auto& [e, c] : count) {
        if (c > 1) p.bad_edges += c - 1;
        if (!count.count({e.second, e.first})) open.push_back(e);
    }
    std::vector<uint32_t> parent(x.size() / 3);
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& e : open) {
        const uint32_t a = find(parent, e.first), b = find(parent, e.second);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
    std::map<uint32_t, std::array<double, 4>> centroid;
    for (const auto& e : open) {
        auto& c = centroid[find(parent, e.first)];
        for (int k = 0; k < 3; ++k) c[k] += x[size_t(e.first) * 3 + k];
        c[3] += 1;
    }
    p.openings = (uint32_t)centroid.size();
    p.cap_area = 0;
    for (const auto& e : open) {
        const auto& c = centroid[find(parent, e.first)];
        double a[3], b[3];
        for (int k = 0; k < 3; ++k) a[k] = x[size_t(e.first) * 3 + k] - c[k] / c[3], b[k] = x[size_t(e.second) * 3 + k] - c[k] / c[3];
        const double cr[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
        p.cap_area += 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    }
    p.area = 0;
    for (size_t t = 0; t < p.tri.size(); t += 3) {
        const float *a = &x[size_t(p.tri[t]) * 3], *b = &x[size_t(p.tri[t + 1]) * 3], *c = &x[size_t(p.tri[t + 2]) * 3];
        const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        p.area += 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    }
    TorsoRegions whole;
    const std::vector<uint8_t> all(p.tri.size() / 3, kRegionChest);
    whole.init(p.tri.data(), all.size(), all.data(), x.data(), x.size() / 3);
    p.volume_l = whole.volumes_l(x.data()).chest_l;
}

// The welded character's connected parts, largest enclosed volume first.
std::vector<Part> character_parts(const Character& ch, const std::vector<uint32_t>& rep) {
    std::vector<uint32_t> parent(ch.vertex_count());
    std::iota(parent.begin(), parent.end(), 0u);
    std::vector<uint32_t> wt;
    std::vector<int32_t> src;
    for (uint32_t t = 0; t < ch.triangle_count(); ++t) {
        const uint32_t a = rep[ch.indices[t * 3]], b = rep[ch.indices[t * 3 + 1]], c = rep[ch.indices[t * 3 + 2]];
        if (a == b || b == c || a == c) continue;
        wt.insert(wt.end(), {a, b, c});
        src.push_back((int32_t)t);
        for (uint32_t o : {b, c}) {
            const uint32_t ra = find(parent, a), ro = find(parent, o);
            if (ra != ro) parent[std::max(ra, ro)] = std::min(ra, ro);
        }
    }
    std::map<uint32_t, Part> by_root;
    for (size_t t = 0; t < src.size(); ++t) {
        Part& p = by_root[find(parent, wt[t * 3])];
        p.tri.insert(p.tri.end(), wt.begin() + t * 3, wt.begin() + t * 3 + 3);
        p.source.push_back(src[t]);
    }
    std::vector<Part> parts;
    for (auto& [r, p] : by_root) {
        analyse_part(ch.positions, p);
        parts.push_back(std::move(p));
    }
    std::stable_sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) { return a.volume_l > b.volume_l; });
    return parts;
}

// Whether at least 80% of part a's vertices lie within `tol` of part b's surface.
bool wraps(const Character& ch, const Part& a, const Part& b, double tol, double* share) {
    std::vector<uint32_t> inner(b.source.begin(), b.source.end());
    detail::TriangleGrid g;
    g.build(&ch.positions, &ch.indices, inner);
    std::vector<uint32_t> vs(a.tri.begin(), a.tri.end());
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    size_t near = 0;
    for (uint32_t v : vs) near += g.closest(&ch.positions[size_t(v) * 3]).distance < tol;
    *share = vs.empty() ? 0 : (double)near / vs.size();
    return near >= 0.8 * vs.size();
}

// Which part is the body: the one enclosing the most volume, unless it is a shell over another
// large part (clothes: at least 80% of its vertices within 2% of the height of that part's
// surface), in which case the part inside it is. `clothing` marks every part that lies on the
// body that way (a suit, a shirt); other parts (a separate head or limb, eyes, a hat) are not.
size_t body_part(const Character& ch, const std::vector<Part>& parts, std::vector<uint8_t>& clothing, std::string& note) {
    size_t body = 0;
    const double tol = 0.02 * (ch.height_m > 0 ? ch.height_m : 1.7);
    double share = 0;
    for (bool changed = true; changed;) {
        changed = false;
        for (size_t i = 0; i < parts.size(); ++i) {
            if (i == body || parts[i].volume_l < 0.3 * parts[body].volume_l || !wraps(ch, parts[body], parts[i], tol, &share)) continue;
            char b[200];
            std::snprintf(b, sizeof b, "a part of %zu triangles wraps the body within %.0f mm (%.0f%% of its vertices): taken as clothing",
                          parts[body].tri.size() / 3, tol * 1e3, 100.0 * share);
            note = b;
            body = i, changed = true;
            break;
        }
    }
    clothing.assign(parts.size(), 0);
    for (size_t i = 0; i < parts.size(); ++i) clothing[i] = i != body && wraps(ch, parts[i], parts[body], tol, &share);
    return body;
}

// Chest / stomach labels: torso triangles (those nearest a chest or stomach triangle of the
// fitted template) split by the horizontal plane that gives both capped halves the same volume.
void split_torso(MeasureSurface& s, const std::vector<uint8_t>& torso) {
    const size_t F = s.tri.size() / 3;
    std::vector<double> cy(F, 0);
    for (size_t t = 0; t < F; ++t)
        for (int k = 0; k < 3; ++k) cy[t] += s.x[size_t(s.tri[t * 3 + k]) * 3 + 1] / 3.0;
    auto label = [&](double y) {
        for (size_t t = 0; t < F; ++t) s.region[t] = !torso[t] ? kRegionNone : cy[t] > y ? kRegionChest : kRegionStomach;
    };
    double lo = INFINITY, hi = -INFINITY;
    for (size_t t = 0; t < F; ++t)
        if (torso[t]) lo = std::min(lo, cy[t]), hi = std::max(hi, cy[t]);
    for (int it = 0; it < 40 && lo < hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        label(mid);
        TorsoRegions r;
        r.init(s.tri.data(), F, s.region.data(), s.x.data(), s.x.size() / 3);
        const TorsoVolumes v = r.volumes_l(s.x.data());
        (v.chest_l > v.stomach_l ? lo : hi) = mid;
    }
    label(0.5 * (lo + hi));
}

Status on_character(Context& cx, const BodyPart& body, MeasureSurface& s) {
    s.kind = "character";
    s.x = cx.ch.positions;
    s.tri = body.tri;
    s.source_triangle = body.source;
    s.d = cx.deltas;
    s.openings = body.openings;
    s.opening_area_share = body.cap_area / std::max(1e-12, body.area);
    // Torso triangles: nearest fitted-template triangle in the chest or stomach region.
    detail::TriangleGrid g;
    g.build(&cx.fitted, &cx.model.triangles, {});
    const size_t F = s.tri.size() / 3;
    std::vector<uint8_t> torso(F, 0);
    for (size_t t = 0; t < F; ++t) {
        float c[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k)
            for (int q = 0; q < 3; ++q) c[q] += s.x[size_t(s.tri[t * 3 + k]) * 3 + q] / 3.f;
        const detail::ClosestHit h = g.closest(c);
        torso[t] = h.triangle >= 0 && cx.model.region[h.triangle] != kRegionNone;
    }
    s.region.assign(F, kRegionNone);
    split_torso(s, torso);
    return {};
}

void on_fitted_template(Context& cx, MeasureSurface& s) {
    s.kind = "fitted template";
    s.x = cx.fitted;
    s.tri = cx.model.triangles;
    s.region = cx.model.region;
    s.source_triangle.assign(cx.TT, -1);
    s.d = cx.fitted_bases;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}

void finish_surface(MeasureSurface& s) {
    const size_t F = s.tri.size() / 3;
    s.torso.init(s.tri.data(), F, s.region.data(), s.x.data(), s.x.size() / 3);
    const std::vector<uint8_t> all(F, kRegionChest);
    s.whole.init(s.tri.data(), F, all.data(), s.x.data(), s.x.size() / 3);
    s.v0 = s.whole.volumes_l(s.x.data()).chest_l;
    s.rest = s.torso.volumes_l(s.x.data());
}

}  // namespace

Status find_body(Context& cx) {
    const double H = cx.ch.height_m > 0 ? cx.ch.height_m : 1.7;
    const double tol = 1e-4 * H;  // 0.17 mm on a 1.7 m body: seams split by primitives, UVs or Draco quantization
    const std::vector<uint32_t> rep = weld_by_tolerance(cx.ch.positions, tol);
    std::vector<Part> parts = character_parts(cx.ch, rep);
    if (parts.empty()) return Status::error(cx.at + "no triangles to measure on");
    std::string shell;
    std::vector<uint8_t> clothing;
    const size_t bi = body_part(cx.ch, parts, clothing, shell);
    BodyPart& b = cx.body;
    b.notes.clear();
    if (!shell.empty()) b.notes.push_back(shell);
    b.vertex.assign(cx.N, 0);
    b.clothing.assign(cx.N, 0);
    for (size_t i = 0; i < parts.size(); ++i) {
        if (i == bi) continue;
        b.notes.push_back(fmt("left out of the measurement: a separate part of %.0f triangles", (double)parts[i].tri.size() / 3) +
                          (clothing[i] ? " (it lies on the body: clothing)"
                                       : parts[i].openings ? " (an open surface: an accessory or a separate piece)"
                                                           : " (closed: an accessory, eyes or a separate piece)"));
        if (clothing[i])
            for (int32_t t : parts[i].source)
                for (int k = 0; k < 3; ++k) b.clothing[cx.ch.indices[size_t(t) * 3 + k]] = 1;
    }
    std::vector<std::string> notes = std::move(b.notes);
    std::vector<uint8_t> cloth = std::move(b.clothing);
    b = std::move(parts[bi]);
    b.notes = std::move(notes), b.clothing = std::move(cloth);
    b.weld_tolerance_m = tol;
    b.vertex.assign(cx.N, 0);
    for (int32_t t : b.source)
        for (int k = 0; k < 3; ++k) b.vertex[cx.ch.indices[size_t(t) * 3 + k]] = 1;
    return {};
}

Status build_measure_surface(Context& cx) {
    MeasureSurface& s = cx.surface;
    s = MeasureSurface{};
    if (cx.exact) {
        s.kind = "character";
        s.x = cx.ch.positions;
        s.tri = cx.ch.indices;
        s.region = cx.model.region;
        s.source_triangle.resize(cx.TT);
        std::iota(s.source_triangle.begin(), s.source_triangle.end(), 0);
        s.d = cx.deltas;
        finish_surface(s);
        cx.character_closed = true;
        cx.out.report.measurement = s.kind;
        return {};
    }
    MeasureSurface& c = cx.character_surface;
    c = MeasureSurface{};
    c.weld_tolerance_m = cx.body.weld_tolerance_m;
    s.notes = cx.body.notes;
    const BodyPart& body = cx.body;
    if (Status st = on_character(cx, body, c); !st) return st;
    finish_surface(c);
    const bool oriented = body.bad_edges <= body.tri.size() / 300;
    cx.character_closed = body.volume_l > 0 && body.cap_area <= kMaxCapShare * body.area && oriented;
    {
        std::vector<uint8_t> torso_vertex(cx.N, 0);
        for (size_t t = 0; t < c.region.size(); ++t)
            if (c.region[t] != kRegionNone)
                for (int k = 0; k < 3; ++k) torso_vertex[c.tri[t * 3 + k]] = 1;
        const size_t n = (size_t)std::count(torso_vertex.begin(), torso_vertex.end(), 1);
        if (n < kCoarseTorsoVertices)
            s.notes.push_back(fmt("COARSE MESH: the torso has only %.0f vertices (%.0f or more carry the breathing's shape): the volume can be "
                                  "held, the chest share and where the body moves only roughly",
                                  (double)n, (double)kCoarseTorsoVertices));
    }
    if (cx.character_closed) {
        s.notes.push_back(fmt("measured on the character's own body: %.0f triangles, %.0f openings capped (%.1f%% of its area)",
                              (double)body.tri.size() / 3, (double)body.openings, 100 * body.cap_area / body.area));
        std::vector<std::string> notes = std::move(s.notes);
        s = c;
        s.notes = std::move(notes);
    } else {
        on_fitted_template(cx, s);
        finish_surface(s);
        const std::string why = body.volume_l <= 0 ? "it encloses no positive volume (inside out?)"
                                : !oriented ? fmt("%.0f edges are used twice in one direction (not consistently oriented)", (double)body.bad_edges)
                                            : fmt("its %.0f openings would need caps over %.1f%% of its area (more than %.0f%%)",
                                                  (double)body.openings, 100 * body.cap_area / std::max(1e-12, body.area), 100 * kMaxCapShare);
        s.notes.push_back("the character's surface cannot be closed (" + why +
                          "): calibrated on the fitted template; the report also gives the best measurement on the character");
    }
    cx.out.report.measurement = s.kind;
    for (const std::string& n : s.notes) cx.out.report.notes.push_back(n);
    return {};
}

Measure measure_positions(const MeasureSurface& s, const std::vector<float>& x) {
    Measure r;
    r.dv = s.whole.volumes_l(x.data()).chest_l - s.v0;
    const TorsoVolumes now = s.torso.volumes_l(x.data());
    r.chest = now.chest_l - s.rest.chest_l;
    r.torso = now.torso_l() - s.rest.torso_l();
    r.share = chest_share(s.rest, now);
    return r;
}

Measure measure_weights(const MeasureSurface& s, const std::vector<double>& w, std::vector<float>& tmp) {
    tmp = s.x;
    for (size_t m = 0; m < s.d.size(); ++m) {
        if (w[m] == 0) continue;
        const float wm = (float)w[m];
        for (size_t i = 0; i < tmp.size(); ++i) tmp[i] += wm * s.d[m][i];
    }
    return measure_positions(s, tmp);
}

void linear_response(const MeasureSurface& s, std::vector<double>& gV, std::vector<double>& gC) {
    const size_t M = s.d.size();
    std::vector<float> tmp;
    gV.assign(M, 0), gC.assign(M, 0);
    for (size_t m = 0; m < M; ++m) {
        std::vector<double> w(M, 0.0);
        w[m] = 1e-2;
        const Measure a = measure_weights(s, w, tmp);
        w[m] = -1e-2;
        const Measure b = measure_weights(s, w, tmp);
        gV[m] = (a.dv - b.dv) / 2e-2, gC[m] = (a.chest - b.chest) / 2e-2;
    }
}

}  // namespace pneuma::baker::bake
