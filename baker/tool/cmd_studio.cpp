// pneuma-bake studio --asset A.pnb --character C.glb [--clip BREATH.pnc] --out DIR: the breath
// studio page (pneuma::baker::write_studio).
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "pneuma/baker/studio.hpp"
#include "share_path.hpp"

namespace pneuma::tool {

Runner cmd_studio(CLI::App& app) {
    app.description(
        "the breath studio: edit a character's breathing in the browser, on the runtime in WebAssembly\n\n"
        "Writes a self-contained folder with a web page (docs/studio.md): the character with its own animation,\n"
        "sliders for chest share, amplitude, rate, inhale:exhale and pose intensity, a keyframe timeline for v(t)\n"
        "and s(t), recordings, a heat map and .pnc export. Serve it with scripts/demo-view.sh DIR. The page and its\n"
        "WebAssembly modules come from share/pneuma/studio beside pneuma-bake's bin/ folder (the build option\n"
        "PNEUMA_BUILD_WASM makes them; the environment variable PNEUMA_STUDIO_DIR overrides the folder).\n");
    auto o = std::make_shared<baker::StudioOptions>();
    app.add_option("--asset", o->asset, "the baked asset (pneuma-bake bake)")->type_name("A.pnb")->required();
    app.add_option("--character", o->character, "the character it was baked from: .glb, .gltf or .obj")->type_name("C.glb")->required();
    app.add_option("--clip", o->clip, "a breath clip the page starts playing")->type_name("BREATH.pnc");
    app.add_option("--out", o->out, "the folder to write")->type_name("DIR")->required();
    return [o] {
        o->page_dir = share_path("PNEUMA_STUDIO_DIR", "studio");
        baker::StudioResult r;
        if (baker::Status s = baker::write_studio(*o, r); !s) return fail(s.message());
        std::printf("wrote the breath studio into %s/ (%zu files); serve it with scripts/demo-view.sh %s\n", o->out.c_str(),
                    r.written.size(), o->out.c_str());
        for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
        return 0;
    };
}

}  // namespace pneuma::tool
