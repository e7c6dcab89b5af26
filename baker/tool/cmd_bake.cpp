// pneuma-bake bake --model M --character C --out O.pnb [--gltf O.glb] [--clip breath.pnc|breath.csv]
//                   [--breathing-animation separate|merge] ...
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/learned_view.hpp"

namespace pneuma::tool {

namespace {

struct BakeArgs {
    std::string model, character, clip, report;
    baker::BakeOutputs outs;
    baker::BakeOptions o;
    baker::ImportOptions io;
    float sparsity_mm = 0, quantization_mm = 0, compress_mm = 0;
    bool quiet = false;
};

int run_bake(BakeArgs& a) {
    a.o.sparsity_tolerance_m = a.sparsity_mm * 1e-3f;
    a.o.quantization_tolerance_m = a.quantization_mm * 1e-3f;
    a.o.compress_tolerance_m = a.compress_mm * 1e-3f;
    baker::BakeOutputs& outs = a.outs;
    if (a.o.table == baker::TableChoice::Auto && outs.morph.mode == baker::MorphMode::Collapsed) a.o.table = baker::TableChoice::LinearV;
    baker::BreathingModelView model;
    if (a.model == "synthetic") {
        model = baker::make_synthetic_model();
    } else if (baker::Status s = baker::load_model_view(a.model, model); !s) {
        return fail("bake: " + s.message());
    }
    if (!a.clip.empty())
        if (baker::Status s = baker::load_breath_samples(a.clip, 30.f, outs.clip); !s) return fail(s.message());
    if (!a.report.empty()) outs.report_json = a.report + ".json", outs.report_text = a.report + ".txt", outs.heatmap_prefix = a.report;
    ProgressBar bar;
    baker::Progress p;
    if (!a.quiet) p.fn = &ProgressBar::draw, p.user = &bar;
    baker::BakeResult r;
    if (baker::Status s = baker::bake_to_files(model, a.character, a.io, a.o, outs, p, r); !s) return fail(s.message());
    if (!a.quiet) std::fprintf(stderr, "%s", r.report.text().c_str());
    return 0;
}

}  // namespace

Runner cmd_bake(CLI::App& app) {
    app.description(
        "bake a breathing model onto a character: .pnb, glTF with morph targets, report\n\n"
        "Fits the model's body template to your character (glTF, GLB with or without Draco, or OBJ; skinned or not;\n"
        "any scale and axes; T- or A-pose), transfers the breathing bases onto its vertices, calibrates them so that\n"
        "the volume change is v litres and the chest share is s, maps the breathing pose onto its joints, and writes\n"
        "the runtime asset. Optionally also the character as glTF with breathing morph targets (and a weights\n"
        "animation playing a breath clip, beside the character's own animations, which it keeps) and a report with\n"
        "heat maps. Progress on stderr, then the report's text.\n"
        "Guide: docs/artists.md.\n");
    auto a = std::make_shared<BakeArgs>();
    a->sparsity_mm = a->o.sparsity_tolerance_m * 1e3f;
    a->quantization_mm = a->o.quantization_tolerance_m * 1e3f;
    a->compress_mm = a->o.compress_tolerance_m * 1e3f;
    const std::string io = "Inputs and outputs", frame = "Character frame (detected unless given)", bake = "Bake",
                      gltf = "glTF output (with --gltf)";
    app.add_option("--model", a->model, "the learned breathing model (pneuma-bake learn), or 'synthetic' for a built-in test model")
        ->type_name("M.pnml")->required()->group(io);
    app.add_option("--character", a->character, "the character to bake onto: .glb, .gltf (Draco too) or .obj")
        ->type_name("C.glb")->required()->group(io);
    app.add_option("--out", a->outs.pnb, "the runtime asset to write")->type_name("O.pnb")->required()->group(io);
    app.add_option("--gltf", a->outs.gltf, "also write the character with breathing morph targets (.glb or .gltf); it keeps "
                   "its materials, textures, UVs, skin and animations")->type_name("O.glb")->group(io);
    app.add_option("--clip", a->clip, "breath clip the glTF animates (morph weights): a .pnc of pneuma-bake clip or breath, "
                   "keyed at 30 frames/s, or CSV rows time_s,s,v (seconds, chest share, litres)")->type_name("breath.pnc")->group(io);
    app.add_option("--report", a->report, "write PREFIX.json, PREFIX.txt and heat maps PREFIX_chest.png, PREFIX_stomach.png")
        ->type_name("PREFIX")->group(io);
    app.add_flag("--quiet", a->quiet, "no progress bar and no report text on stderr")->group(io);
    app.add_option("--joint-map", a->io.joint_map_path, "JSON mapping canonical joint names to your skeleton's (docs/artists.md)")
        ->type_name("map.json")->group(frame);
    const std::vector<std::pair<std::string, baker::Axis>> axes = {
        {"auto", baker::Axis::Auto}, {"+x", baker::Axis::PosX}, {"-x", baker::Axis::NegX}, {"+y", baker::Axis::PosY},
        {"-y", baker::Axis::NegY},   {"+z", baker::Axis::PosZ}, {"-z", baker::Axis::NegZ},
        // A bare axis name means its positive direction (--up z is --up +z).
        {"x", baker::Axis::PosX},    {"y", baker::Axis::PosY},  {"z", baker::Axis::PosZ}};
    add_choice(app, "--up", a->io.up, axes, "the file's up axis (auto: the format's +y, or the skeleton's hips -> head)")->group(frame);
    add_choice(app, "--forward", a->io.forward, axes, "the axis the character faces (auto: +z, or from the skeleton)")->group(frame);
    app.add_option("--unit-scale", a->io.unit_scale, "metres per file unit, e.g. 0.01 for centimetres (auto: 1 when the height "
                   "is 0.3-3 units, else cm, dm, inch or mm, whichever gives a height nearest 1.7 m)")
        ->type_name("F")->check(above(0))->default_str("auto")->group(frame);
    add_choice(app, "--path", a->o.path, {{"auto", baker::BakePath::Auto}, {"exact", baker::BakePath::Exact}, {"transfer", baker::BakePath::Transfer}},
               "exact: the character has the model's own topology; transfer: any other mesh; auto: exact when the topology matches")
        ->group(bake);
    app.add_flag_callback("--no-calibrate", [a]() { a->o.calibrate = false; }, "skip the calibration of volume change (v) and chest share (s)")->group(bake);
    app.add_flag_callback("--no-limb-fit", [a]() { a->o.fit_limbs = false; }, "transfer: fit only the torso non-rigidly, scale the limbs globally")
        ->group(bake);
    add_choice(app, "--table", a->o.table, {{"auto", baker::TableChoice::Auto}, {"linear", baker::TableChoice::LinearV}, {"bicubic", baker::TableChoice::Bicubic}},
               "weight table w(s, v): cubic in s and linear in v, or bicubic; auto: linear when it holds the calibration within 1% "
               "(and with --morph collapsed)")
        ->group(bake);
    app.add_option("--sparsity-mm", a->sparsity_mm, "drop vertices that no basis moves more than this over the control range (mm)")
        ->type_name("MM")->check(at_least(0))->group(bake);
    app.add_option("--quantization-mm", a->quantization_mm, "store bases as int16 when their error is at most this (mm), else float32")
        ->type_name("MM")->check(above(0))->group(bake);
    app.add_option("--compress-mm", a->compress_mm, "keep the fewest of the character's own principal bases whose largest error "
                   "over every vertex and the whole control range is at most this (mm)")
        ->type_name("MM")->check(at_least(0))->group(bake);
    app.add_flag_callback("--no-compress", [a]() { a->o.compress = false; }, "write the model's components as the bases, "
                          "one each (ordered by importance), uncompressed")->group(bake);
    app.add_flag_callback("--no-normals", [a]() { a->o.normals = false; }, "no normal delta bases")->group(bake);
    app.add_flag_callback("--no-pose", [a]() { a->o.pose = false; }, "no breathing pose on the character's joints")->group(bake);
    add_choice(app, "--morph", a->outs.morph.mode, {{"bases", baker::MorphMode::Bases}, {"collapsed", baker::MorphMode::Collapsed}},
               "glTF morph targets: one per basis (weights w_m(s, v)), or two, A + v B, at the fixed chest share --s")
        ->group(gltf);
    app.add_option("--s", a->outs.morph.s, "chest share of the collapsed targets, and of the default weights (0 stomach .. 1 chest)")
        ->type_name("S")->check(in_range(0, 1))->group(gltf);
    app.add_option("--k", a->outs.morph.k, "only the first K bases (most important first) become morph targets")
        ->type_name("K")->check(at_least(1))->default_str("all")->group(gltf);
    add_choice(app, "--breathing-animation", a->outs.gltf_options.breathing_animation,
               {{"separate", baker::BreathingAnimationMode::Separate}, {"merge", baker::BreathingAnimationMode::Merge}},
               "where the --clip animation goes beside the character's own animations (its walk): its own animation "
               "'breathing', played at the same time, or merged into each of them, looped over that animation's duration")
        ->group(gltf);
    app.add_flag("--draco", a->outs.gltf_options.draco, "Draco-compress the glTF's attributes and indices (morph targets stay plain)")
        ->group(gltf);
    return [a] {
        a->o.joint_map_path = a->io.joint_map_path;
        return run_bake(*a);
    };
}

}  // namespace pneuma::tool
