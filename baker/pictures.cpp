// pneuma-bake render's pictures (see pictures.hpp).
#include "pneuma/baker/pictures.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "pneuma/baker/breathing.hpp"
#include "pneuma/baker/render.hpp"
#include "pneuma/baker/shape_space.hpp"

namespace pneuma::baker {

namespace {

// Distinct, mirrored part colours (left and right the same hue, a little lighter on the right).
Rgb part_color(int part) {
    static const Rgb base[] = {{0.85f, 0.75f, 0.55f}, {0.65f, 0.55f, 0.80f}, {0.90f, 0.45f, 0.40f}, {0.95f, 0.70f, 0.30f},
                               {0.55f, 0.75f, 0.45f}, {0.45f, 0.70f, 0.85f}, {0.80f, 0.50f, 0.75f}, {0.40f, 0.55f, 0.90f},
                               {0.50f, 0.85f, 0.80f}, {0.75f, 0.80f, 0.35f}, {0.85f, 0.55f, 0.55f}};
    int k = part;
    bool right = false;
    if (part >= P_L_CLAVICLE) {
        k = P_PELVIS + 1 + (part - P_L_CLAVICLE) / 2;
        right = (part - P_L_CLAVICLE) % 2 == 1;
    }
    Rgb c = base[k % 11];
    if (right) c = {0.6f * c.r + 0.4f, 0.6f * c.g + 0.4f, 0.6f * c.b + 0.4f};
    return c;
}

std::vector<Rgb> vertex_colors_from_faces(const RiggedBody& t, const std::vector<Rgb>& face_colors) {
    std::vector<Rgb> c(t.mesh.positions.size());
    std::vector<int> n(c.size(), 0);
    for (size_t f = 0; f < t.mesh.triangles.size(); ++f)
        for (uint32_t v : t.mesh.triangles[f]) {
            // Take the first face's colour: parts stay crisp instead of blending at seams.
            if (n[v]++ == 0) c[v] = face_colors[f];
        }
    return c;
}

}  // namespace

Status write_pictures(const RiggedBody& tmpl, const PictureOptions& o, const std::string& dir,
                      std::vector<std::string>* written) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (!std::filesystem::is_directory(dir)) return Status::error(dir + ": cannot create directory");
    auto save = [&](const std::string& name, const Image& img) -> Status {
        const std::string path = dir + "/" + name;
        if (Status s = write_png(path, img); !s) return s;
        if (written) written->push_back(path);
        return {};
    };
    const auto& T = tmpl.mesh.triangles;
    int step = 0;
    const int steps = 4;
    auto tick = [&](const char* stage) { return o.progress.report(float(step++) / steps, stage); };
    if (!tick("template")) return Status::error("render: cancelled");
    {
        BodyPicture pic;
        pic.title = tmpl.name + ": " + std::to_string(tmpl.mesh.positions.size()) + " vertices, " +
                    std::to_string(T.size()) + " triangles";
        pic.positions = tmpl.mesh.positions;
        pic.triangles = T;
        pic.height_px = o.height_px;
        if (Status s = save("template.png", render_body_views(pic)); !s) return s;
        std::vector<Rgb> fc(T.size());
        for (size_t f = 0; f < T.size(); ++f) fc[f] = part_color(tmpl.face_part[f]);
        const std::vector<Rgb> parts = vertex_colors_from_faces(tmpl, fc);
        pic.title = "19 parts (SCAPE)";
        pic.colors = parts;
        if (Status s = save("template_parts.png", render_body_views(pic)); !s) return s;
        for (size_t f = 0; f < T.size(); ++f)
            fc[f] = tmpl.face_region[f] == R_CHEST ? Rgb{0.90f, 0.35f, 0.30f}
                    : tmpl.face_region[f] == R_STOMACH ? Rgb{0.30f, 0.50f, 0.90f} : Rgb{0.80f, 0.78f, 0.75f};
        const std::vector<Rgb> regions = vertex_colors_from_faces(tmpl, fc);
        char title[128];
        std::snprintf(title, sizeof title, "regions: chest (red), stomach (blue), split y = %.3f m", tmpl.split_y);
        pic.title = title;
        pic.colors = regions;
        if (Status s = save("template_regions.png", render_body_views(pic)); !s) return s;
    }
    if (!tick("subjects")) return Status::error("render: cancelled");
    Rng rng(o.seed);
    std::vector<ShapedBody> bodies;
    std::vector<std::string> captions;
    for (int i = 0; i < std::max(1, o.subjects); ++i) {
        const ShapeParams p = sample_shape(rng, i % 2 == 0 ? BodySex::male : BodySex::female);
        bodies.push_back(make_body(tmpl, p));
        char cap[96];
        std::snprintf(cap, sizeof cap, "%s %.2f m BMI %.1f", sex_name(p.sex), p.height_m, p.bmi);
        captions.push_back(cap);
    }
    {
        std::vector<std::span<const Vec3>> spans;
        for (const auto& b : bodies) spans.push_back(b.positions);
        if (Status s = save("subjects.png", render_lineup(spans, T, captions, "subjects from the shape space (seed " + std::to_string(o.seed) + ")", o.height_px)); !s)
            return s;
    }
    if (!tick("breathing")) return Status::error("render: cancelled");
    // Maximum inhale, chest versus stomach breathing, for the first man and the first woman;
    // breathing fields only (no correlated pose or noise), as the paper's heat maps show them.
    for (size_t i = 0; i < std::min<size_t>(2, bodies.size()); ++i) {
        const ShapedBody& b = bodies[i];
        Rng r2(o.seed + 17 + i);
        const BreathingTraits tr = sample_traits(r2, b);
        const Breather br(tmpl, b, tr);
        BreathTarget chest{tr.ic_l, 0.9, 0, false}, stomach{tr.ic_l, 0.15, 0, false};
        const BreathScan sc = br.breathe(chest), ss = br.breathe(stomach);
        double max_mm = 0;
        for (const auto* scan : {&sc, &ss})
            for (double d : distances_mm(scan->positions, b.positions)) max_mm = std::max(max_mm, d);
        const std::string who = sex_name(b.params.sex);
        for (int k = 0; k < 2; ++k) {
            const BreathScan& s = k ? ss : sc;
            char title[160];
            std::snprintf(title, sizeof title, "%s, full inhale %.2f L, %s (s = %.2f)", who.c_str(),
                          s.volume_change_l, k ? "stomach" : "chest", s.chest_share);
            BodyPicture pic;
            pic.title = title;
            pic.positions = s.positions;
            pic.triangles = T;
            pic.reference = b.positions;
            pic.max_mm = max_mm;
            pic.height_px = o.height_px;
            if (Status st = save("inhale_" + who + (k ? "_stomach.png" : "_chest.png"), render_body_views(pic)); !st) return st;
        }
    }
    o.progress.report(1.0f, "done");
    return {};
}

}  // namespace pneuma::baker
