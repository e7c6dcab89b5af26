// pneuma-bake preview --asset A.pnb --character C.glb --s S --v V --out posed.obj|.glb
#include <cstdio>
#include <string>
#include <vector>

#include "commands.hpp"
#include "pneuma/baker/preview.hpp"

namespace pneuma::tool {

Runner cmd_preview(CLI::App& app) {
    app.description(
        "write the character as the runtime deforms it at (s, v)\n\n"
        "Loads a baked asset and the character it was baked from, evaluates the weights w(s, v) and the deltas\n"
        "exactly as an engine does (pn_weights, pn_evaluate), and writes the deformed character: OBJ in the file's\n"
        "frame, or glTF/GLB (with the character's own animations). For checking a bake in a viewer or DCC tool.\n");
    struct Args {
        std::string asset, character, out;
        baker::PreviewOptions o;
    };
    auto a = std::make_shared<Args>();
    app.add_option("--asset", a->asset, "the baked asset (pneuma-bake bake)")->type_name("A.pnb")->required();
    app.add_option("--character", a->character, "the character it was baked from: .glb, .gltf or .obj")->type_name("C.glb")->required();
    app.add_option("--out", a->out, "the deformed character to write: .obj, .glb or .gltf")->type_name("OUT.glb")->required();
    app.add_option("--s", a->o.s, "breathing type: chest share, 0 stomach .. 1 chest (clamped to the asset's range)")
        ->type_name("S")->check(finite());
    app.add_option("--v", a->o.v, "volume change from rest, litres (clamped to the asset's range)")->type_name("V")->check(finite());
    return [a] {
        std::vector<std::string> notes;
        if (baker::Status s = baker::preview_to_file(a->asset, a->character, a->out, a->o, {}, &notes); !s) return fail(s.message());
        for (const std::string& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
        return 0;
    };
}

}  // namespace pneuma::tool
