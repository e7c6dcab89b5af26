// pneuma-bake reconstruct: the BreathSCAPE reference mesh (eq. 4) for given controls.
#include <cstdio>

#include "commands.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "pneuma/baker/model_file.hpp"

namespace pneuma::tool {

namespace {

struct ReconstructArgs {
    std::string model, out;
    baker::BreathParams p;
};

int run_reconstruct(const ReconstructArgs& a) {
    baker::BreathParams p = a.p;
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(a.model, bytes); !s) return fail(s.message());
    baker::LearnedModel model;
    if (baker::Status s = baker::read_model(bytes.span(), a.model, model); !s) return fail(s.message());
    const pn_weight_table_header& h = model.table_header;
    if (p.s < h.s_min || p.s > h.s_max || p.v < h.v_min || p.v > h.v_max)
        std::fprintf(stderr, "pneuma-bake: reconstruct: note: (s, v) = (%g, %g) is clamped to the model's range s [%g, %g], v [%g, %g] L\n", p.s, p.v, h.s_min, h.s_max, h.v_min, h.v_max);
    baker::BreathScape bs;
    if (baker::Status s = bs.init(model); !s) return fail(s.message());
    std::vector<double> x;
    bs.reconstruct(p, x);
    char comment[160];
    std::snprintf(comment, sizeof(comment), "pneuma BreathSCAPE reconstruction: s=%g v=%g L gender=%g pose_intensity=%g", p.s, p.v, p.gender, p.pose_intensity);
    if (baker::Status s = baker::write_obj(a.out, x, model.mesh.triangles, comment); !s) return fail(s.message());
    return 0;
}

}  // namespace

Runner cmd_reconstruct(CLI::App& app) {
    app.description(
        "BreathSCAPE mesh for (s, v, gender) from a model\n\n"
        "Solves the paper's BreathSCAPE reconstruction (eq. 4: the model's mean shape and pose for the gender,\n"
        "deformed for the breathing type s and volume change v, then one sparse Poisson solve for the vertices) and\n"
        "writes the mesh as OBJ, in metres. The reference the baked runtime is measured against.\n");
    auto a = std::make_shared<ReconstructArgs>();
    app.add_option("--model", a->model, "the learned model (pneuma-bake learn)")->type_name("model.pnml")->required();
    app.add_option("--s", a->p.s, "breathing type: chest share, 0 stomach .. 1 chest (clamped to the model's range)")
        ->type_name("S")->check(finite())->required();
    app.add_option("--v", a->p.v, "volume change from rest, litres (clamped to the model's range)")->type_name("V")->check(finite())->required();
    app.add_option("--gender", a->p.gender, "male (0), female (1) or a blend G between them")
        ->type_name("male|female|G")
        ->transform(CLI::Transformer({{"male", "0"}, {"m", "0"}, {"female", "1"}, {"f", "1"}}).description(""))
        ->check(in_range(0, 1))
        ->default_str("male");
    app.add_option("--pose-intensity", a->p.pose_intensity, "scale of the breathing pose (0: none)")->type_name("K")->check(finite());
    app.add_option("--out", a->out, "the mesh to write")->type_name("mesh.obj")->required();
    return [a] { return run_reconstruct(*a); };
}

}  // namespace pneuma::tool
