// Compression (bake stage compress.cpp, docs/characters.md#compression): the bake's bases are the
// character's own principal deltas. Every figure here is measured from the runtime's output
// (pn_weights, pn_evaluate) of the compressed asset and of the uncompressed one baked from the same
// model and character, at (s, v) points off the bake's sampling grid.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/pneuma.h"
#include "ci.hpp"
#include "tool_support.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;

namespace {

constexpr double kTolMm = 0.05;  // the default compression tolerance (BakeOptions)

// The synthetic model with four more components: two combinations of its own three (nothing
// new), a bump on a few chest vertices (`bump_mm` per unit weight where it is, next to nothing in
// energy) and a faint field over the whole torso (`faint_mm`, well under the tolerance). The
// deltas then span five directions; the bump is the smallest of them in energy but not in its
// largest displacement. Template fields only (no G_m), so the exact path uses them as they are.
BreathingModelView seven_component_model(double bump_mm, double faint_mm) {
    BreathingModelView m = make_synthetic_model();
    m.gradients.clear();
    const size_t V = m.vertices.size() / 3;
    auto& U = m.displacement;
    std::vector<float> c3(V * 3), c4(V * 3), bump(V * 3, 0.f), faint(V * 3, 0.f);
    for (size_t i = 0; i < V * 3; ++i) c3[i] = 0.6f * U[0][i] - 0.5f * U[1][i], c4[i] = 0.4f * U[2][i] + 0.3f * U[1][i];
    // The bump: around the most forward vertex at 60-75% of the height, falling to 0 at 4 cm.
    float ylo = 1e9f, yhi = -1e9f;
    for (size_t v = 0; v < V; ++v) ylo = std::min(ylo, m.vertices[v * 3 + 1]), yhi = std::max(yhi, m.vertices[v * 3 + 1]);
    size_t top = 0;
    for (size_t v = 0; v < V; ++v) {
        const float h = (m.vertices[v * 3 + 1] - ylo) / (yhi - ylo);
        if (h > 0.6f && h < 0.75f && m.vertices[v * 3 + 2] > m.vertices[top * 3 + 2]) top = v;
    }
    for (size_t v = 0; v < V; ++v) {
        double r2 = 0, moving = 0;
        for (int k = 0; k < 3; ++k) {
            const double d = m.vertices[v * 3 + k] - m.vertices[top * 3 + k];
            r2 += d * d, moving += std::fabs(U[0][v * 3 + k]) + std::fabs(U[1][v * 3 + k]);
        }
        const double f = std::max(0.0, 1.0 - std::sqrt(r2) / 0.04);
        bump[v * 3 + 2] = (float)(bump_mm * 1e-3 * f * f);
        if (moving > 0) faint[v * 3 + 1] = (float)(faint_mm * 1e-3 * std::sin(9.0 * m.vertices[v * 3 + 1]));
    }
    U.push_back(c3), U.push_back(c4), U.push_back(bump), U.push_back(faint);
    const uint32_t K = m.s_knots, M0 = m.basis_count, M = M0 + 4;
    std::vector<float> t(size_t(K) * M * 2, 0.f);
    for (uint32_t k = 0; k < K; ++k) {
        const float s = (float)k / (K - 1);
        for (uint32_t c = 0; c < M0; ++c)
            for (int q = 0; q < 2; ++q) t[(k * M + c) * 2 + q] = m.table[(k * M0 + c) * 2 + q];
        const float slope[4] = {0.3f + 0.2f * s, 0.5f - 0.3f * s, 0.4f + 0.6f * s * s, 1.f};
        for (uint32_t c = 0; c < 4; ++c) t[(k * M + M0 + c) * 2 + 1] = slope[c];
    }
    m.table = t;
    m.basis_count = M;
    return m;
}

std::string tmp_path(const std::string& name) { return (fs::temp_directory_path() / ("pneuma_compress_test_" + name)).string(); }

nlohmann::json read_json(const std::string& path) {
    AlignedBytes b;
    REQUIRE(read_file(path, b));
    return nlohmann::json::parse(b.data(), b.data() + b.size());
}

struct Loaded {
    AlignedBytes bytes;
    pn_baked b{};
    uint32_t M = 0, N = 0;
    float s0 = 0, s1 = 1, v0 = 0, v1 = 1;
};
void load(const std::vector<uint8_t>& pnb, Loaded& l) {
    l.bytes = AlignedBytes(pnb.data(), pnb.size());
    REQUIRE(pn_baked_load(l.bytes.data(), l.bytes.size(), &l.b) == PN_OK);
    l.M = pn_baked_basis_count(&l.b), l.N = pn_baked_vertex_count(&l.b);
    pn_baked_ranges(&l.b, &l.s0, &l.s1, &l.v0, &l.v1);
}

// The first k bases of an asset at (s, v), every vertex (positions or normals).
std::vector<float> eval(const Loaded& l, float s, float v, uint32_t k, bool normals = false) {
    std::vector<float> w(l.M + 1), d(size_t(l.N) * 3);
    pn_weights(&l.b, s, v, w.data(), l.M + 1);
    pn_eval_job job{};
    job.baked = &l.b, job.weights = w.data(), job.k = k, job.out = d.data(), job.out_stride = 12, job.out_count = l.N;
    job.flags = normals ? PN_EVAL_NORMALS : 0;
    REQUIRE(pn_evaluate(&job) == PN_OK);
    return d;
}

double max_diff(const std::vector<float>& a, const std::vector<float>& b) {
    double worst = 0;
    for (size_t i = 0; i < a.size(); i += 3) {
        double e = 0;
        for (int k = 0; k < 3; ++k) e += ((double)a[i + k] - b[i + k]) * ((double)a[i + k] - b[i + k]);
        worst = std::max(worst, std::sqrt(e));
    }
    return worst;
}

// (s, v) points off the bake's sampling grid (compress.cpp: 8 per knot interval in s; 8 per knot
// interval in v for a bicubic table, 9 evenly for a linear one): inside every `stride`-th grid
// interval at 0.2 .. 0.8 of its width in both coordinates, and on the range's edges (where the
// largest deltas are) at such points of the other coordinate; never a grid point.
std::vector<std::array<float, 2>> off_grid(const Loaded& l, int stride = 2) {
    const pn_weight_table_header* t = l.b.table;
    const int gs = 8 * int(t->s_knots - 1), gv = t->kind == PN_TABLE_BICUBIC ? 8 * int(t->v_knots - 1) : 8;
    auto inside = [&](int g) {
        std::vector<double> u;
        for (int q = 0; q < g; q += stride) u.push_back((q + 0.5 + 0.3 * std::sin(1.7 * q + g)) / g);
        return u;
    };
    std::vector<double> us = inside(gs), uv = inside(gv);
    const size_t ns = us.size(), nv = uv.size();
    us.push_back(0.0), us.push_back(1.0), uv.push_back(0.0), uv.push_back(1.0);
    std::vector<std::array<float, 2>> p;
    for (size_t i = 0; i < us.size(); ++i)
        for (size_t j = 0; j < uv.size(); ++j)
            if (i < ns || j < nv)  // not a corner of the range (a grid point)
                p.push_back({l.s0 + (l.s1 - l.s0) * (float)us[i], l.v0 + (l.v1 - l.v0) * (float)uv[j]});
    return p;
}

struct Pair {
    BakeResult u, c;
    Loaded lu, lc;
};
void bake_pair(const BreathingModelView& m, const Character& ch, BakeOptions o, Pair& p) {
    o.compress = false;
    REQUIRE(bake_character(m, ch, o, {}, p.u));
    o.compress = true;
    REQUIRE(bake_character(m, ch, o, {}, p.c));
    load(p.u.pnb, p.lu);
    load(p.c.pnb, p.lc);
}

// The largest |compressed - uncompressed| (all bases of each) and the largest uncompressed delta
// over the off-grid points (metres).
void compare(const Pair& p, double& worst, double& peak, bool normals = false) {
    worst = 0, peak = 0;
    const std::vector<float> zero(size_t(p.lu.N) * 3, 0.f);
    for (const auto& sv : off_grid(p.lu)) {
        const std::vector<float> du = eval(p.lu, sv[0], sv[1], p.lu.M, normals), dc = eval(p.lc, sv[0], sv[1], p.lc.M, normals);
        worst = std::max(worst, max_diff(du, dc));
        peak = std::max(peak, max_diff(du, zero));
    }
}

}  // namespace

TEST_CASE("bake: compression keeps the fewest principal bases within the tolerance, off the sampling grid") {
    const BreathingModelView m = seven_component_model(2.0, 0.002);
    const Character ch = character_from_vertices("template", m.vertices, m.triangles);
    BakeOptions o;
    o.quantization_tolerance_m = 1e-9f;  // float32 storage: the comparison sees compression alone
    Pair p;
    bake_pair(m, ch, o, p);
    CHECK(p.u.report.basis_count == 7);
    CHECK(p.c.report.compressed);
    CHECK(p.c.report.model_basis_count == 7);
    double worst, peak;
    compare(p, worst, peak);
    MESSAGE("compressed " << p.c.report.basis_count << " of 7 components: max |compressed - uncompressed| " << worst * 1e3
                          << " mm off the grid (report: " << p.c.report.compression_error_mm << " mm), of " << peak * 1e3 << " mm");
    // Five directions move; the faint one is under the tolerance, the bump is not.
    CHECK(p.c.report.basis_count == 4);
    CHECK(worst * 1e3 <= kTolMm);
    CHECK(p.c.report.compression_error_mm <= kTolMm);
    // Fewest: one basis less misses the tolerance (measured, against the uncompressed asset).
    double fewer = 0;
    for (const auto& sv : off_grid(p.lu))
        fewer = std::max(fewer, max_diff(eval(p.lu, sv[0], sv[1], p.lu.M), eval(p.lc, sv[0], sv[1], p.lc.M - 1)));
    MESSAGE("with one basis less: " << fewer * 1e3 << " mm");
    CHECK(fewer * 1e3 > kTolMm);
    // The report and the asset's metadata say so.
    const auto j = nlohmann::json::parse(p.c.report.json());
    CHECK(j["compression"]["model_components"] == 7);
    CHECK(j["compression"]["bases"] == 4);
    CHECK(p.c.report.text().find("compression: 7 model components -> 4 bases") != std::string::npos);
    uint64_t meta_size = 0;
    const char* meta_text = pn_baked_metadata(&p.lc.b, &meta_size);
    const std::string meta(meta_text, meta_size);
    CHECK(nlohmann::json::parse(meta)["bake"]["model_components"] == 7);
    // Smaller: 4 bases' planes instead of 7.
    CHECK(p.c.pnb.size() < p.u.pnb.size() * 0.7);
}

TEST_CASE("bake: compressed level of detail: the reported error of the first k bases is the measured one, decreasing with k") {
    const BreathingModelView m = seven_component_model(2.0, 0.002);
    const Character ch = character_from_vertices("template", m.vertices, m.triangles);
    BakeOptions o;
    o.quantization_tolerance_m = 1e-9f;
    Pair p;
    bake_pair(m, ch, o, p);
    const uint32_t M = p.lc.M;
    std::vector<double> measured(M + 1, 0.0), energy(M + 1, 0.0);
    const auto pts = off_grid(p.lc, 1);
    for (const auto& sv : pts) {
        const std::vector<float> full = eval(p.lc, sv[0], sv[1], M);
        for (uint32_t k = 0; k <= M; ++k) {
            const std::vector<float> dk = eval(p.lc, sv[0], sv[1], k);
            measured[k] = std::max(measured[k], max_diff(full, dk));
            for (size_t i = 0; i < full.size(); ++i) energy[k] += ((double)full[i] - dk[i]) * ((double)full[i] - dk[i]);
        }
    }
    for (uint32_t k = 0; k <= M; ++k) {
        const double reported = pn_baked_lod_error_mm(&p.lc.b, k), u = pn_baked_lod_error_mm(&p.lu.b, std::min(k, p.lu.M));
        MESSAGE("k = " << k << ": reported " << reported << " mm, measured " << measured[k] * 1e3 << " mm, residual energy "
                       << energy[k] << " m^2; uncompressed asset's first k: " << u << " mm");
        // The report's grid is denser than this one in places and sparser in others: within 2%.
        CHECK(measured[k] * 1e3 <= reported * 1.02 + 1e-4);
        CHECK(measured[k] * 1e3 >= reported * 0.98 - 1e-4);
        CHECK(reported == doctest::Approx(p.c.report.lod_error_mm.size() > k ? p.c.report.lod_error_mm[k] : 0.f));
        if (k > 0) {
            // Energy order: every basis takes away less than the one before it, and the largest
            // error falls with every basis.
            CHECK(energy[k] < energy[k - 1]);
            if (k > 1) CHECK(energy[k - 2] - energy[k - 1] >= energy[k - 1] - energy[k]);
            CHECK(reported < pn_baked_lod_error_mm(&p.lc.b, k - 1));
        }
    }
    // The principal bases are orthogonal (one-hot weights through the runtime).
    std::vector<std::vector<float>> b(M, std::vector<float>(size_t(p.lc.N) * 3));
    for (uint32_t i = 0; i < M; ++i) {
        std::vector<float> w(M, 0.f);
        w[i] = 1.f;
        pn_eval_job job{};
        job.baked = &p.lc.b, job.weights = w.data(), job.k = M, job.out = b[i].data(), job.out_stride = 12, job.out_count = p.lc.N;
        REQUIRE(pn_evaluate(&job) == PN_OK);
    }
    for (uint32_t i = 0; i < M; ++i)
        for (uint32_t j = 0; j < i; ++j) {
            double dot = 0, ni = 0, nj = 0;
            for (size_t x = 0; x < b[i].size(); ++x) dot += (double)b[i][x] * b[j][x], ni += (double)b[i][x] * b[i][x], nj += (double)b[j][x] * b[j][x];
            CHECK(std::fabs(dot) <= 1e-4 * std::sqrt(ni * nj));
        }
    // Today's order (the model's components by importance) errs more at every k below the full set.
    CHECK(pn_baked_lod_error_mm(&p.lc.b, 1) < pn_baked_lod_error_mm(&p.lu.b, 1));
    CHECK(pn_baked_lod_for_error(&p.lc.b, 0.5f) < pn_baked_lod_for_error(&p.lu.b, 0.5f));
}

TEST_CASE("bake: compression keeps a linear-in-v table linear (pn_collapse exact) and the normals follow the bases") {
    const BreathingModelView m = seven_component_model(2.0, 0.002);
    const Character ch = character_from_vertices("template", m.vertices, m.triangles);
    BakeOptions o;
    o.table = TableChoice::LinearV;
    o.quantization_tolerance_m = 1e-9f;
    Pair p;
    bake_pair(m, ch, o, p);
    REQUIRE(p.u.raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V);
    CHECK(p.c.raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V);
    CHECK(p.c.report.table == "cubic_s_linear_v");
    double worst, peak;
    compare(p, worst, peak);
    MESSAGE("linear table: " << p.c.report.basis_count << " bases, max |compressed - uncompressed| " << worst * 1e3 << " mm; collapse error "
                             << p.c.report.collapse_error_mm << " mm");
    CHECK(worst * 1e3 <= kTolMm);
    // A + v B from pn_collapse against pn_evaluate, off the grid.
    const uint32_t A = pn_baked_affected_count(&p.lc.b), M = p.lc.M;
    std::vector<float> ca(size_t(A) * 3), cb(ca.size()), d(ca.size()), w(M);
    double collapse = 0;
    for (const auto& sv : off_grid(p.lc, 3)) {
        REQUIRE(pn_collapse(&p.lc.b, sv[0], M, ca.data(), cb.data(), A) == PN_OK);
        pn_weights(&p.lc.b, sv[0], sv[1], w.data(), M);
        REQUIRE(pn_evaluate_sparse(&p.lc.b, w.data(), M, 0, d.data(), 12, A) == PN_OK);
        for (size_t i = 0; i < d.size(); ++i) collapse = std::max(collapse, std::fabs(d[i] - (ca[i] + (double)sv[1] * cb[i])));
    }
    CHECK(collapse < 1e-6);
    CHECK(p.c.report.collapse_error_mm < 1e-3);
    // Normals follow the same linear map as the positions: the compressed asset at (s, v) equals
    // the uncompressed one evaluated at the model weights its bases stand for (basis_from_model),
    // positions and normal deltas alike.
    const uint32_t Mu = p.lu.M, Mm = p.c.report.model_basis_count;
    double map_err = 0, map_nerr = 0, npeak = 0;
    const std::vector<float> zero(size_t(p.lu.N) * 3, 0.f);
    for (const auto& sv : off_grid(p.lc, 3)) {
        pn_weights(&p.lc.b, sv[0], sv[1], w.data(), M);
        std::vector<double> wm(Mm, 0.0);
        for (uint32_t i = 0; i < M; ++i)
            for (uint32_t c = 0; c < Mm; ++c) wm[c] += w[i] * p.c.basis_from_model[i][c];
        std::vector<float> wu(Mu, 0.f);
        for (uint32_t i = 0; i < Mu; ++i)
            for (uint32_t c = 0; c < Mm; ++c) wu[i] += (float)(p.u.weights_from_model[i][c] * wm[c]);
        for (int normals = 0; normals < 2; ++normals) {
            std::vector<float> du(size_t(p.lu.N) * 3);
            pn_eval_job job{};
            job.baked = &p.lu.b, job.weights = wu.data(), job.k = Mu, job.out = du.data(), job.out_stride = 12, job.out_count = p.lu.N;
            job.flags = normals ? PN_EVAL_NORMALS : 0;
            REQUIRE(pn_evaluate(&job) == PN_OK);
            const double e = max_diff(du, eval(p.lc, sv[0], sv[1], M, normals));
            (normals ? map_nerr : map_err) = std::max(normals ? map_nerr : map_err, e);
            if (normals) npeak = std::max(npeak, max_diff(du, zero));
        }
    }
    MESSAGE("through the model's weights: positions " << map_err * 1e3 << " mm, normal deltas " << map_nerr << " of " << npeak);
    CHECK(map_err < 1e-6);
    CHECK(npeak > 1e-3);
    CHECK(map_nerr <= 1e-5 * npeak);
    // The full evaluation's normal deltas against the uncompressed asset's: the two combinations
    // (c3, c4) move the vertices exactly as the components they combine, but their normal deltas,
    // finite differences at unit weight, are not exactly those combinations' (a normal is not
    // linear in the displacement); that part, which no displacement stands for, is not kept.
    double nworst, npeak2;
    compare(p, nworst, npeak2, true);
    MESSAGE("normal deltas: max |compressed - uncompressed| " << nworst << " of " << npeak2);
    CHECK(nworst <= 0.05 * npeak2);
}

// Issue 18's targets on the shared characters with the committed default model, measured from
// the runtime alone: the compressed asset's first k bases (pn_weights + pn_evaluate with job.k = k)
// against the uncompressed asset's 20 bases (the model's components, as the bake wrote them
// before compression), both int16 as shipped, at points between the bake's samples and on the
// range's edges. The asset's own LOD table (pn_baked_lod_error_mm) is checked against the same
// measurement of the compressed asset's first k against its full set.
TEST_CASE("bake: compression on the shared characters with the default model: bases, level-of-detail error, size") {
    const fs::path model = PNEUMA_DEFAULT_MODEL, cesium = fs::path(PNEUMA_SHARED_DATA) / "characters" / "CesiumMan.glb";
    if (!fs::exists(model)) return pneuma_test::skip("the default model " + model.string() + " is absent (build the target pneuma_default_model)");
    BreathingModelView m;
    REQUIRE(load_model_view(model.string(), m));
    for (int which = 0; which < 2; ++which) {
        Character ch;
        std::string name = which == 0 ? "default body" : "CesiumMan";
        if (which == 0) {
            ch = character_from_vertices(name, m.vertices, m.triangles);
        } else {
            if (!fs::exists(cesium)) {
                pneuma_test::skip(cesium.string() + " is absent");
                continue;
            }
            REQUIRE(import_character(cesium.string(), {}, ch));
        }
        CAPTURE(name);
        Pair p;
        bake_pair(m, ch, {}, p);
        REQUIRE(p.lu.M == m.basis_count);
        const uint32_t K = p.lc.M;
        const std::vector<uint32_t> levels = {4, 6, K};
        std::vector<double> vs_reference(levels.size(), 0.0), vs_full(levels.size(), 0.0);
        double peak = 0;
        const std::vector<float> zero(size_t(p.lu.N) * 3, 0.f);
        for (const auto& sv : off_grid(p.lu)) {
            const std::vector<float> ref = eval(p.lu, sv[0], sv[1], p.lu.M), full = eval(p.lc, sv[0], sv[1], K);
            peak = std::max(peak, max_diff(ref, zero));
            for (size_t q = 0; q < levels.size(); ++q) {
                const std::vector<float> dk = eval(p.lc, sv[0], sv[1], std::min(levels[q], K));
                vs_reference[q] = std::max(vs_reference[q], max_diff(ref, dk));
                vs_full[q] = std::max(vs_full[q], max_diff(full, dk));
            }
        }
        MESSAGE(name << ": " << p.c.report.model_basis_count << " components -> " << K << " bases; max |delta| " << peak * 1e3
                     << " mm; against the 20-basis deltas: k = 4: " << vs_reference[0] * 1e3 << " mm, k = 6: " << vs_reference[1] * 1e3
                     << " mm, all " << K << ": " << vs_reference[2] * 1e3 << " mm; pn_baked_lod_error_mm(4 / 6) = "
                     << pn_baked_lod_error_mm(&p.lc.b, 4) << " / " << pn_baked_lod_error_mm(&p.lc.b, 6) << " mm (uncompressed asset's: "
                     << pn_baked_lod_error_mm(&p.lu.b, 4) << " / " << pn_baked_lod_error_mm(&p.lu.b, 6) << " mm); .pnb "
                     << p.u.pnb.size() << " -> " << p.c.pnb.size() << " bytes");
        CHECK(K <= 12);
        CHECK(vs_reference[0] * 1e3 <= 5.0);
        CHECK(vs_reference[1] * 1e3 <= 2.0);
        CHECK(vs_reference[2] * 1e3 <= kTolMm);
        // The asset's LOD table is the measured error of its first k: not exceeded between the
        // writer's samples (2% for the points between them), and not loose (this grid is sparser
        // than the writer's and misses its worst point by up to 3.5%).
        for (size_t q = 0; q + 1 < levels.size(); ++q) {
            const double reported = pn_baked_lod_error_mm(&p.lc.b, levels[q]);
            CHECK(vs_full[q] * 1e3 <= reported * 1.02 + 1e-3);
            CHECK(vs_full[q] * 1e3 >= reported * 0.95 - 1e-3);
        }
        CHECK(p.c.pnb.size() < p.u.pnb.size() * 0.7);
        // The normal deltas of the full evaluation are kept too.
        double nworst, npeak;
        compare(p, nworst, npeak, true);
        MESSAGE(name << ": normal deltas: max |compressed - uncompressed| " << nworst << " of " << npeak);
        CHECK(nworst <= 2e-3 * npeak);
    }
}

TEST_CASE("pneuma-bake bake --compress-mm and --no-compress") {
    const BreathingModelView m = make_synthetic_model();
    const std::string obj = tmp_path("cli.obj"), pnb = tmp_path("cli.pnb"), rep = tmp_path("cli_report");
    std::string text = "o body\n";
    for (size_t v = 0; v < m.vertices.size() / 3; ++v)
        text += "v " + std::to_string(m.vertices[v * 3]) + " " + std::to_string(m.vertices[v * 3 + 1]) + " " + std::to_string(m.vertices[v * 3 + 2]) + "\n";
    for (size_t t = 0; t < m.triangles.size() / 3; ++t)
        text += "f " + std::to_string(m.triangles[t * 3] + 1) + " " + std::to_string(m.triangles[t * 3 + 1] + 1) + " " +
                std::to_string(m.triangles[t * 3 + 2] + 1) + "\n";
    REQUIRE(write_file_atomic(obj, text));
    auto report = [&] { return read_json(rep + ".json"); };
    pneuma_test::ToolRun r = pneuma_test::run_tool("bake --quiet --model synthetic --character " + obj + " --out " + pnb + " --report " + rep);
    INFO(r.out);
    REQUIRE(r.code == 0);
    auto j = report();
    CHECK(j["compression"]["compressed"] == true);
    CHECK(j["compression"]["tolerance_mm"].get<double>() == doctest::Approx(kTolMm));
    CHECK(j["compression"]["max_error_mm"].get<double>() <= kTolMm);
    const int full = j["compression"]["bases"];
    REQUIRE(full >= 2);
    // A tolerance just above the error of one basis less keeps one basis less.
    const double loose = j["compression"]["error_by_k_mm"][full - 1].get<double>() * 1.01;
    r = pneuma_test::run_tool("bake --quiet --model synthetic --character " + obj + " --out " + pnb + " --report " + rep + " --compress-mm " +
                              std::to_string(loose));
    REQUIRE(r.code == 0);
    j = report();
    CHECK(j["compression"]["max_error_mm"].get<double>() <= loose);
    CHECK(j["compression"]["bases"].get<int>() == full - 1);
    r = pneuma_test::run_tool("bake --quiet --model synthetic --character " + obj + " --out " + pnb + " --report " + rep + " --no-compress");
    REQUIRE(r.code == 0);
    j = report();
    CHECK(j["compression"]["compressed"] == false);
    CHECK(j["basis_count"] == 3);
    r = pneuma_test::run_tool("bake --model synthetic --character " + obj + " --out " + pnb + " --compress-mm -1");
    CHECK(r.code == 2);  // a usage error (CLI11), nothing written
    CHECK(r.out.find("--compress-mm: -1 is below 0") != std::string::npos);
    for (const std::string& f : {obj, pnb, rep + ".json", rep + ".txt", rep + "_chest.png", rep + "_stomach.png"}) fs::remove(f);
}
