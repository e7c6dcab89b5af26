// bake_to_files (import, bake, glTF, heat maps, reports, each file written atomically), the heat
// map pictures, the collapse error, and the breathing CSV reader for the glTF animation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {

Status load_breath_csv(const std::string& path, std::vector<BreathSample>& out) {
    out.clear();
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes, uint64_t(256) << 20); !s) return s;
    std::string text((const char*)bytes.data(), bytes.size());
    std::istringstream is(text);
    std::string line;
    size_t ln = 0;
    while (std::getline(is, line)) {
        ++ln;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        BreathSample b;
        char extra;
        if (std::sscanf(line.c_str(), "%f,%f,%f %c", &b.time_s, &b.s, &b.v, &extra) != 3) {
            if (out.empty() && ln == 1 && std::isalpha((unsigned char)line[0])) continue;  // header
            return Status::error(path + ":" + std::to_string(ln) + ": expected 'time_s,s,v'");
        }
        if (!std::isfinite(b.time_s) || !std::isfinite(b.s) || !std::isfinite(b.v))
            return Status::error(path + ":" + std::to_string(ln) + ": not a finite number");
        if (!out.empty() && !(b.time_s > out.back().time_s))
            return Status::error(path + ":" + std::to_string(ln) + ": time must increase");
        out.push_back(b);
    }
    if (out.empty()) return Status::error(path + ": no samples");
    return {};
}

Status bake_to_files(const BreathingModelView& model, const std::string& character_path, const ImportOptions& import_options,
                     const BakeOptions& options, const BakeOutputs& outputs, const Progress& progress, BakeResult& out) {
    if (outputs.pnb.empty()) return Status::error("bake: no output .pnb path");
    Character c;
    if (Status s = import_character(character_path, import_options, c); !s) return s;
    if (Status s = bake_character(model, c, options, progress, out); !s) return s;
    std::vector<uint8_t> gltf;
    if (!outputs.gltf.empty()) {
        AlignedBytes img(out.pnb.data(), out.pnb.size());
        pn_baked b;
        if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK) return Status::error(std::string("bake: ") + pn_result_message(r));
        MorphTargetOptions mo = outputs.morph;
        if (mo.mode == MorphMode::Collapsed && out.raw.table_kind != PN_TABLE_CUBIC_S_LINEAR_V) {
            char note[200];
            std::snprintf(note, sizeof note, "collapsed morph targets at s = %.2f: least-squares line over v, max error %.3f mm", mo.s,
                          baked_collapse_error_mm(b, mo.s));
            out.report.notes.push_back(note);
        }
        MorphTargets mt;
        if (Status s = morph_targets_from_baked(b, c.vertex_count(), mo, mt); !s) return Status::error(outputs.gltf + ": " + s.message());
        MorphAnimation an;
        GltfScene scene;
        scene.character = &c;
        scene.targets = &mt;
        if (!outputs.clip.empty()) {
            if (Status s = breathing_animation(b, mo, outputs.clip, an); !s) return Status::error(outputs.gltf + ": " + s.message());
            scene.animation = &an;
        }
        GltfExportOptions go = outputs.gltf_options;
        const bool glb = outputs.gltf.size() >= 4 && outputs.gltf.substr(outputs.gltf.size() - 4) == ".glb";
        go.binary = glb;
        if (Status s = write_character_gltf(scene, go, gltf, &out.report.notes); !s) return Status::error(outputs.gltf + ": " + s.message());
    }
    // Heat maps at maximum inhale from the written asset, on one colour scale.
    std::vector<float> chest_d, stomach_d;
    float smin = 0, smax = 1, vmin = -1, vmax = 3;
    if (!outputs.heatmap_prefix.empty()) {
        AlignedBytes img(out.pnb.data(), out.pnb.size());
        pn_baked b;
        if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK) return Status::error(std::string("bake: ") + pn_result_message(r));
        const uint32_t M = pn_baked_basis_count(&b), N = c.vertex_count();
        pn_baked_ranges(&b, &smin, &smax, &vmin, &vmax);
        std::vector<float> w(M + 1);
        float mx = 0;
        for (auto [s, d] : {std::pair<float, std::vector<float>*>{smax, &chest_d}, {smin, &stomach_d}}) {
            pn_weights(&b, s, vmax, w.data(), M + 1);
            d->assign(size_t(N) * 3, 0.f);
            pn_eval_job job{};
            job.baked = &b, job.weights = w.data(), job.k = M, job.out = d->data(), job.out_stride = 12, job.out_count = N;
            pn_evaluate(&job);
            for (size_t i = 0; i + 2 < d->size(); i += 3)
                mx = std::max(mx, std::sqrt((*d)[i] * (*d)[i] + (*d)[i + 1] * (*d)[i + 1] + (*d)[i + 2] * (*d)[i + 2]) * 1e3f);
        }
        out.report.heatmap_v_l = vmax;
        out.report.heatmap_max_mm = mx;
    }
    // Everything is in memory: write the outputs, each atomically.
    if (Status s = write_file_atomic(outputs.pnb, out.pnb); !s) return s;
    if (!outputs.gltf.empty())
        if (Status s = write_file_atomic(outputs.gltf, gltf); !s) return s;
    if (!outputs.report_json.empty())
        if (Status s = write_file_atomic(outputs.report_json, out.report.json()); !s) return s;
    if (!outputs.report_text.empty())
        if (Status s = write_file_atomic(outputs.report_text, out.report.text()); !s) return s;
    if (!outputs.heatmap_prefix.empty()) {
        const float mx = (float)out.report.heatmap_max_mm;
        const std::string name = std::filesystem::path(character_path).filename().string();
        char title[256];
        std::snprintf(title, sizeof title, "%s: chest breathing (s = %.2f), maximum inhale v = %.2f L", name.c_str(), smax, vmax);
        if (Status s = write_heatmap_png(outputs.heatmap_prefix + "_chest.png", c, chest_d, mx, title); !s) return s;
        std::snprintf(title, sizeof title, "%s: stomach breathing (s = %.2f), maximum inhale v = %.2f L", name.c_str(), smin, vmax);
        if (Status s = write_heatmap_png(outputs.heatmap_prefix + "_stomach.png", c, stomach_d, mx, title); !s) return s;
    }
    return {};
}

// ---- Heat maps and collapse error -----------------------------------------------------------

Image heatmap_image(const Character& c, const std::vector<float>& delta, float max_mm, const std::string& title, int height,
                    BodyViewsLayout* layout) {
    const uint32_t N = c.vertex_count();
    double ground = INFINITY;
    for (uint32_t v = 0; v < N; ++v) ground = std::min(ground, (double)c.positions[size_t(v) * 3 + 1]);
    if (!std::isfinite(ground)) ground = 0;
    // The wider view (across the shoulders) goes first as "front": a character whose facing the
    // import left along X is turned by -90 degrees about Y (x' = -z, z' = x).
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < N; ++v)
        for (int k = 0; k < 3; k += 2) lo[k] = std::min(lo[k], (double)c.positions[size_t(v) * 3 + k]), hi[k] = std::max(hi[k], (double)c.positions[size_t(v) * 3 + k]);
    const bool turn = N > 0 && hi[2] - lo[2] > hi[0] - lo[0];
    auto place = [&](double x, double y, double z) { return turn ? Vec3{-z, y - ground, x} : Vec3{x, y - ground, z}; };
    std::vector<Vec3> rest(N), moved(N);
    for (uint32_t v = 0; v < N; ++v) {
        const float* p = &c.positions[size_t(v) * 3];
        const float* d = &delta[size_t(v) * 3];
        rest[v] = place(p[0], p[1], p[2]);
        moved[v] = place(p[0] + (double)d[0], p[1] + (double)d[1], p[2] + (double)d[2]);
    }
    std::vector<Triangle> tris(c.indices.size() / 3);
    for (size_t t = 0; t < tris.size(); ++t) tris[t] = {c.indices[t * 3], c.indices[t * 3 + 1], c.indices[t * 3 + 2]};
    BodyPicture pic;
    pic.title = title;
    pic.positions = moved;
    pic.triangles = tris;
    pic.reference = rest;
    pic.max_mm = max_mm;
    pic.height_px = height;
    pic.legend_title = "displacement";
    if (layout) *layout = body_views_layout(pic);
    return render_body_views(pic);
}

Status write_heatmap_png(const std::string& path, const Character& c, const std::vector<float>& delta, float max_mm,
                         const std::string& title, int height) {
    if (delta.size() != size_t(c.vertex_count()) * 3) return Status::error(path + ": heat map: one delta per vertex expected");
    if (height < 240 || height > 4096) return Status::error(path + ": heat map: height must be 240 .. 4096 pixels");
    if (c.vertex_count() == 0) return Status::error(path + ": heat map: the character has no vertices");
    return write_png(path, heatmap_image(c, delta, max_mm, title, height));
}

double baked_collapse_error_mm(const pn_baked& b, float s, uint32_t v_samples) {
    const uint32_t M = pn_baked_basis_count(&b), A = pn_baked_affected_count(&b);
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&b, &smin, &smax, &vmin, &vmax);
    std::vector<float> ca(size_t(A) * 3 + 3), cb(ca.size()), d(ca.size()), w(M + 1);
    if (pn_collapse(&b, s, M, ca.data(), cb.data(), A + 1) != PN_OK) return INFINITY;
    double worst = 0;
    for (uint32_t i = 0; i < std::max(2u, v_samples); ++i) {
        const float v = vmin + (vmax - vmin) * i / (std::max(2u, v_samples) - 1);
        pn_weights(&b, s, v, w.data(), M + 1);
        pn_evaluate_sparse(&b, w.data(), M, 0, d.data(), 12, A + 1);
        for (uint32_t x = 0; x < A; ++x) {
            double e2 = 0;
            for (int k = 0; k < 3; ++k) {
                const double e = (double)d[x * 3 + k] - ((double)ca[x * 3 + k] + (double)v * cb[x * 3 + k]);
                e2 += e * e;
            }
            worst = std::max(worst, std::sqrt(e2));
        }
    }
    return worst * 1e3;
}

}  // namespace pneuma::baker
