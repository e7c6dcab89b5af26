// pneuma-bake bake --model M --character C --out O.pnb [--gltf O.glb] [--clip breath.pnc|breath.csv] ...
#include <cstdio>
#include <cstdlib>
#include <string>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/learned_view.hpp"

namespace pneuma::tool {

namespace {

bool num(const std::string& s, float& out) {
    char* end = nullptr;
    out = std::strtof(s.c_str(), &end);
    return !s.empty() && end && *end == 0;
}

bool parse_axis(const std::string& s, baker::Axis& a) {
    static const std::pair<const char*, baker::Axis> k[] = {{"+x", baker::Axis::PosX}, {"-x", baker::Axis::NegX}, {"+y", baker::Axis::PosY},
                                                            {"-y", baker::Axis::NegY}, {"+z", baker::Axis::PosZ}, {"-z", baker::Axis::NegZ}};
    for (auto& [n, v] : k)
        if (s == n) return a = v, true;
    return false;
}

const char* kUsage =
    "usage: pneuma-bake bake --model M.pnml|synthetic --character C.glb|.gltf|.obj --out O.pnb\n"
    "         [--gltf O.glb|.gltf] [--clip breath.pnc|breath.csv] [--report PREFIX] [--joint-map map.json]\n"
    "         [--up +y|-y|+x|-x|+z|-z] [--forward AXIS] [--unit-scale F] [--path auto|exact|transfer]\n"
    "         [--no-calibrate] [--no-limb-fit] [--table auto|linear|bicubic] [--sparsity-mm F] [--quantization-mm F]\n"
    "         [--compress-mm F] [--no-compress]\n"
    "         [--morph bases|collapsed] [--s S] [--k K] [--draco] [--no-normals] [--no-pose] [--quiet]";

}  // namespace

int cmd_bake(const Args& args) {
    std::string model_path, character, report;
    baker::BakeOutputs outs;
    baker::BakeOptions o;
    baker::ImportOptions io;
    std::string clip;
    bool quiet = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto flag = [&](const char* f) { return a == f; };
        if (flag("--no-calibrate")) { o.calibrate = false; continue; }
        if (flag("--no-limb-fit")) { o.fit_limbs = false; continue; }
        if (flag("--no-normals")) { o.normals = false; continue; }
        if (flag("--no-pose")) { o.pose = false; continue; }
        if (flag("--no-compress")) { o.compress = false; continue; }
        if (flag("--quiet")) { quiet = true; continue; }
        if (flag("--draco")) { outs.gltf_options.draco = true; continue; }
        if (i + 1 >= args.size()) return fail("bake: " + a + " needs a value\n" + kUsage);
        const std::string& v = args[++i];
        float f = 0;
        if (flag("--model")) model_path = v;
        else if (flag("--character")) character = v;
        else if (flag("--out")) outs.pnb = v;
        else if (flag("--gltf")) outs.gltf = v;
        else if (flag("--clip")) clip = v;
        else if (flag("--report")) report = v;
        else if (flag("--joint-map")) o.joint_map_path = io.joint_map_path = v;
        else if (flag("--up")) { if (!parse_axis(v, io.up)) return fail("bake: --up: expected +x, -x, +y, -y, +z or -z, got " + v); }
        else if (flag("--forward")) { if (!parse_axis(v, io.forward)) return fail("bake: --forward: expected an axis, got " + v); }
        else if (flag("--unit-scale")) { if (!num(v, f) || !(f > 0)) return fail("bake: --unit-scale: expected a positive number"); io.unit_scale = f; }
        else if (flag("--path")) {
            if (v == "auto") o.path = baker::BakePath::Auto;
            else if (v == "exact") o.path = baker::BakePath::Exact;
            else if (v == "transfer") o.path = baker::BakePath::Transfer;
            else return fail("bake: --path: expected auto, exact or transfer");
        } else if (flag("--table")) {
            if (v == "auto") o.table = baker::TableChoice::Auto;
            else if (v == "linear") o.table = baker::TableChoice::LinearV;
            else if (v == "bicubic") o.table = baker::TableChoice::Bicubic;
            else return fail("bake: --table: expected auto, linear or bicubic");
        } else if (flag("--sparsity-mm")) { if (!num(v, f) || !(f >= 0)) return fail("bake: --sparsity-mm: expected a number >= 0"); o.sparsity_tolerance_m = f * 1e-3f; }
        else if (flag("--quantization-mm")) { if (!num(v, f) || !(f > 0)) return fail("bake: --quantization-mm: expected a positive number"); o.quantization_tolerance_m = f * 1e-3f; }
        else if (flag("--compress-mm")) { if (!num(v, f) || !(f >= 0)) return fail("bake: --compress-mm: expected a number >= 0 (mm)"); o.compress_tolerance_m = f * 1e-3f; }
        else if (flag("--morph")) {
            if (v == "bases") outs.morph.mode = baker::MorphMode::Bases;
            else if (v == "collapsed") outs.morph.mode = baker::MorphMode::Collapsed;
            else return fail("bake: --morph: expected bases or collapsed");
        } else if (flag("--s")) { if (!num(v, f) || f < 0 || f > 1) return fail("bake: --s: expected a number in [0, 1]"); outs.morph.s = f; }
        else if (flag("--k")) { if (!num(v, f) || f < 1) return fail("bake: --k: expected a positive integer"); outs.morph.k = (uint32_t)f; }
        else return fail("bake: unknown option " + a + "\n" + kUsage);
    }
    if (model_path.empty() || character.empty() || outs.pnb.empty()) return fail(std::string("bake: ") + kUsage);
    if (o.table == baker::TableChoice::Auto && outs.morph.mode == baker::MorphMode::Collapsed) o.table = baker::TableChoice::LinearV;
    baker::BreathingModelView model;
    if (model_path == "synthetic") {
        model = baker::make_synthetic_model();
    } else if (baker::Status s = baker::load_model_view(model_path, model); !s) {
        return fail("bake: " + s.message());
    }
    if (!clip.empty())
        if (baker::Status s = baker::load_breath_samples(clip, 30.f, outs.clip); !s) return fail(s.message());
    if (!report.empty()) outs.report_json = report + ".json", outs.report_text = report + ".txt", outs.heatmap_prefix = report;
    ProgressBar bar;
    baker::Progress p;
    if (!quiet) p.fn = &ProgressBar::draw, p.user = &bar;
    baker::BakeResult r;
    if (baker::Status s = baker::bake_to_files(model, character, io, o, outs, p, r); !s) return fail(s.message());
    if (!quiet) std::fprintf(stderr, "%s", r.report.text().c_str());
    return 0;
}

}  // namespace pneuma::tool
