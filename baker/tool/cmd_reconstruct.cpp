// pneuma-bake reconstruct: the BreathSCAPE reference mesh (eq. 4) for given controls.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "commands.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "pneuma/baker/model_file.hpp"

namespace pneuma::tool {

int cmd_reconstruct(const Args& args) {
    const char* usage =
        "usage: pneuma-bake reconstruct --model model.pnml --s S --v V [--gender male|female|G] [--pose-intensity K] --out mesh.obj\n"
        "  S: breathing type (chest share, 0..1); V: volume change in litres; G: 0 male .. 1 female";
    std::string model_path, out;
    baker::BreathParams p;
    bool have_s = false, have_v = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (i + 1 >= args.size()) return fail("reconstruct: '" + a + "' needs a value\n" + usage);
        const std::string& val = args[++i];
        char* end = nullptr;
        const double x = std::strtod(val.c_str(), &end);
        const bool number = end && *end == 0 && !val.empty() && std::isfinite(x);
        if (a == "--model") model_path = val;
        else if (a == "--out") out = val;
        else if (a == "--s" && number) p.s = x, have_s = true;
        else if (a == "--v" && number) p.v = x, have_v = true;
        else if (a == "--gender" && (val == "male" || val == "m")) p.gender = 0;
        else if (a == "--gender" && (val == "female" || val == "f")) p.gender = 1;
        else if (a == "--gender" && number && x >= 0 && x <= 1) p.gender = x;
        else if (a == "--pose-intensity" && number) p.pose_intensity = x;
        else return fail("reconstruct: bad argument '" + a + " " + val + "'\n" + usage);
    }
    if (model_path.empty() || out.empty() || !have_s || !have_v) return fail(std::string("reconstruct: --model, --s, --v and --out are required\n") + usage);
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(model_path, bytes); !s) return fail(s.message());
    baker::LearnedModel model;
    if (baker::Status s = baker::read_model(bytes.span(), model_path, model); !s) return fail(s.message());
    const pn_weight_table_header& h = model.table_header;
    if (p.s < h.s_min || p.s > h.s_max || p.v < h.v_min || p.v > h.v_max)
        std::fprintf(stderr, "pneuma-bake: reconstruct: note: (s, v) = (%g, %g) is clamped to the model's range s [%g, %g], v [%g, %g] L\n", p.s, p.v, h.s_min, h.s_max, h.v_min, h.v_max);
    baker::BreathScape bs;
    if (baker::Status s = bs.init(model); !s) return fail(s.message());
    std::vector<double> x;
    bs.reconstruct(p, x);
    char comment[160];
    std::snprintf(comment, sizeof(comment), "pneuma BreathSCAPE reconstruction: s=%g v=%g L gender=%g pose_intensity=%g", p.s, p.v, p.gender, p.pose_intensity);
    if (baker::Status s = baker::write_obj(out, x, model.mesh.triangles, comment); !s) return fail(s.message());
    return 0;
}

}  // namespace pneuma::tool
