// bake_character: a breathing model onto one character, as a list of its stages (context.hpp).
#include <chrono>

#include "context.hpp"

namespace pneuma::baker {

Status bake_character(const BreathingModelView& model, const Character& ch, const BakeOptions& o, const Progress& progress, BakeResult& out) {
    const auto t0 = std::chrono::steady_clock::now();
    out = BakeResult{};
    out.report.model = model.name;
    out.report.character = ch.source;
    if (Status s = validate_model_view(model); !s) return s;
    if (Status s = validate_character(ch); !s) return s;
    bake::Context cx(model, ch, o, progress, out);
    cx.at = ch.source + ": ";
    cx.N = ch.vertex_count(), cx.M = model.basis_count;
    cx.TV = model.vertices.size() / 3, cx.TT = model.triangles.size() / 3;
    if (cx.cancelled(0.f, "align")) return cx.cancel();

    using Stage = Status (*)(bake::Context&);
    const Stage common[] = {bake::classify_template, bake::map_skeleton, bake::classify_character};
    const Stage exact[] = {bake::solve_bases};
    const Stage transfer[] = {bake::find_body, bake::align_template, bake::fit_template, bake::solve_bases, bake::transfer_bases};
    const Stage finish[] = {bake::build_measure_surface, bake::calibrate_weights, bake::normal_bases, bake::compress_bases, bake::map_pose,
                            bake::write_asset,           bake::measure_fidelity};
    for (Stage s : common)
        if (Status r = s(cx); !r) return r;
    if (cx.exact) {
        for (Stage s : exact)
            if (Status r = s(cx); !r) return r;
    } else {
        for (Stage s : transfer)
            if (Status r = s(cx); !r) return r;
    }
    for (Stage s : finish)
        if (Status r = s(cx); !r) return r;
    out.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.report(1.f, "done");
    return {};
}

}  // namespace pneuma::baker
