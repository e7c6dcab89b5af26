// pneuma_compare_bakes: what a learned model's compact storage (.pnml version 2) changes for the
// user. Bakes the float32 model and its compact copy onto each character with the bake's
// defaults, evaluates both assets with the runtime over a grid of (s, v) off the knots of the
// baked weight table and of the model's, and prints the largest vertex difference (mm) and the largest
// difference of the volume change (litres) between the two. Volumes are measured where the bake
// measures them: on the character's own mesh when it is closed (the runtime's vertices), else on
// the bake's measurement surface (the fitted template) with the runtime's weights.
//   usage: pneuma_compare_bakes FLOAT.pnml COMPACT.pnml [--default-body] [CHARACTER ...]
//                               [--max-mm X] [--max-volume-l Y]
// --default-body bakes onto the demo's default body (the default template shaped with the shape
// space's defaults: the exact path); exits 1 when a limit is exceeded (docs/default-model.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/character.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/pneuma.h"

using namespace pneuma::baker;

namespace {

struct Baked {
    BakeResult result;
    AlignedBytes image;
    pn_baked asset{};
};

bool bake_one(const BreathingModelView& model, const Character& c, Baked& out) {
    if (Status s = bake_character(model, c, BakeOptions{}, {}, out.result); !s) {
        std::fprintf(stderr, "%s\n", s.message().c_str());
        return false;
    }
    out.image = AlignedBytes(out.result.pnb.data(), out.result.pnb.size());
    const pn_result r = pn_baked_load(out.image.data(), out.image.size(), &out.asset);
    if (r != PN_OK) std::fprintf(stderr, "%s: %s\n", c.source.c_str(), pn_result_message(r));
    return r == PN_OK;
}

// Runtime deltas (N x 3) and the weights in model order at (s, v).
void evaluate(const Baked& b, float s, float v, std::vector<float>& delta, std::vector<double>& model_weights) {
    const uint32_t M = b.asset.info->basis_count, N = b.asset.info->vertex_count;
    std::vector<float> w(M + 1);
    pn_weights(&b.asset, s, v, w.data(), M + 1);
    delta.assign(size_t(N) * 3, 0.f);
    pn_eval_job job{};
    job.baked = &b.asset, job.weights = w.data(), job.k = M, job.out = delta.data(), job.out_stride = 12, job.out_count = N;
    pn_evaluate(&job);
    // The written bases are combinations of the model's components (BakeResult::basis_from_model).
    const auto& map = b.result.basis_from_model;
    model_weights.assign(map.empty() ? 0 : map[0].size(), 0.0);
    for (uint32_t i = 0; i < M; ++i)
        for (size_t c = 0; c < model_weights.size(); ++c) model_weights[c] += w[i] * map[i][c];
}

double volume_l(const Baked& b, const Character& c, const std::vector<float>& delta, const std::vector<double>& w) {
    if (b.result.report.measurement == "character") {
        std::vector<float> x = c.positions;
        for (size_t i = 0; i < x.size(); ++i) x[i] += delta[i];
        return triangle_mesh_volume_l(x, c.indices);
    }
    std::vector<float> x = b.result.measure_vertices;
    for (size_t m = 0; m < w.size(); ++m)
        for (size_t i = 0; i < x.size(); ++i) x[i] += float(w[m] * b.result.measure_deltas[m][i]);
    return triangle_mesh_volume_l(x, b.result.measure_triangles);
}

// One grid point in each interval between the knots of a table axis (at least `min_points`),
// 0.31 of the way in: off the baked table's knots and off the model's, which sit halfway
// between the baked ones on the s axis (0.05, 0.15, ... against 0, 0.1, ...).
std::vector<float> between_knots(float lo, float hi, uint32_t knots, uint32_t min_points) {
    const uint32_t n = std::max(knots > 1 ? knots - 1 : 1u, min_points);
    std::vector<float> out;
    for (uint32_t i = 0; i < n; ++i) out.push_back(lo + (hi - lo) * (i + 0.31f) / n);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: pneuma_compare_bakes FLOAT.pnml COMPACT.pnml [--default-body] [CHARACTER ...] [--max-mm X] [--max-volume-l Y]\n");
        return 2;
    }
    BreathingModelView view[2];
    for (int k = 0; k < 2; ++k)
        if (Status s = load_model_view(argv[1 + k], view[k]); !s) return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
    std::vector<std::string> characters;
    double max_mm = INFINITY, max_volume_l = INFINITY;
    bool default_body = false;
    for (int i = 3; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--max-mm" && i + 1 < argc) max_mm = std::atof(argv[++i]);
        else if (a == "--max-volume-l" && i + 1 < argc) max_volume_l = std::atof(argv[++i]);
        else if (a == "--default-body") default_body = true;
        else characters.push_back(a);
    }
    const std::string scratch = (std::filesystem::temp_directory_path() / ("pneuma_compare_" + std::to_string(::getpid()))).string();
    if (default_body) {
        const RiggedBody& tmpl = default_template();
        const ShapedBody body = make_body(tmpl, ShapeParams{});
        std::vector<double> x(body.positions.size() * 3);
        for (size_t v = 0; v < body.positions.size(); ++v)
            for (int k = 0; k < 3; ++k) x[v * 3 + k] = body.positions[v][k];
        std::filesystem::create_directories(scratch);
        characters.insert(characters.begin(), scratch + "/default_body.obj");
        if (Status s = write_obj(characters.front(), x, view[0].triangles, "the demo's default body"); !s)
            return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
    }
    bool ok = true;
    for (const std::string& path : characters) {
        Character c;
        if (Status s = import_character(path, ImportOptions{}, c); !s) return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
        Baked b[2];
        for (int k = 0; k < 2; ++k)
            if (!bake_one(view[k], c, b[k])) return 1;
        const pn_weight_table_header& h = *b[0].asset.table;
        const std::vector<float> ss = between_knots(h.s_min, h.s_max, h.s_knots, 8), vs = between_knots(h.v_min, h.v_max, h.v_knots, 8);
        double worst_mm = 0, worst_dv = 0, worst_rel = 0, largest_mm = 0;
        float at_s = 0, at_v = 0;
        std::vector<float> d[2];
        std::vector<double> w[2];
        for (float s : ss)
            for (float v : vs) {
                double vol[2];
                for (int k = 0; k < 2; ++k) {
                    evaluate(b[k], s, v, d[k], w[k]);
                    vol[k] = volume_l(b[k], c, d[k], w[k]);
                }
                for (size_t i = 0; i < d[0].size(); i += 3) {
                    double e = 0, l = 0;
                    for (int j = 0; j < 3; ++j) e += double(d[1][i + j] - d[0][i + j]) * (d[1][i + j] - d[0][i + j]), l += double(d[0][i + j]) * d[0][i + j];
                    largest_mm = std::max(largest_mm, std::sqrt(l) * 1e3);
                    if (std::sqrt(e) * 1e3 > worst_mm) worst_mm = std::sqrt(e) * 1e3, at_s = s, at_v = v;
                }
                worst_dv = std::max(worst_dv, std::fabs(vol[1] - vol[0]));
                if (std::fabs(v) >= 0.5f) worst_rel = std::max(worst_rel, std::fabs(vol[1] - vol[0]) / std::fabs(v));
            }
        const BakeReport& r0 = b[0].result.report;
        const BakeReport& r1 = b[1].result.report;
        std::printf("%s: %s path, measured on the %s; %zu x %zu (s, v) off the knots (s %.3f..%.3f, v %.2f..%.2f L)\n",
                    std::filesystem::path(path).filename().c_str(), r0.path.c_str(), r0.measurement.c_str(), ss.size(), vs.size(), ss.front(),
                    ss.back(), vs.front(), vs.back());
        std::printf("  largest vertex difference %.4f mm (at s %.3f, v %.2f L; largest displacement %.1f mm)\n", worst_mm, at_s, at_v, largest_mm);
        std::printf("  largest volume-change difference %.3g L (%.3g of |v|, |v| >= 0.5 L)\n", worst_dv, worst_rel);
        std::printf("  calibration scale: float32 %.3f..%.3f, compact %.3f..%.3f; volume error %.3f%% / %.3f%%\n", r0.calibration_scale_min,
                    r0.calibration_scale_max, r1.calibration_scale_min, r1.calibration_scale_max, r0.max_volume_error * 100, r1.max_volume_error * 100);
        if (worst_mm > max_mm || worst_dv > max_volume_l) {
            std::printf("FAIL: above the limits (%.4g mm, %.4g L)\n", max_mm, max_volume_l);
            ok = false;
        }
    }
    std::filesystem::remove_all(scratch);
    return ok ? 0 : 1;
}
