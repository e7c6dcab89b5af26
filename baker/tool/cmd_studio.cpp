// pneuma-bake studio --asset A.pnb --character C.glb [--clip idle.pnc] --out DIR: the breath
// studio page (pneuma::baker::write_studio).
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "pneuma/baker/studio.hpp"
#include "share_path.hpp"

namespace pneuma::tool {

int cmd_studio(const Args& args) {
    const char* usage =
        "usage: pneuma-bake studio --asset A.pnb --character C.glb|.gltf [--clip BREATH.pnc] --out DIR\n"
        "  writes the breath studio page into DIR (serve it: scripts/demo-view.sh DIR); the page and its\n"
        "  WebAssembly modules come from share/pneuma/studio beside pneuma-bake's bin/ (PNEUMA_STUDIO_DIR overrides)";
    baker::StudioOptions o;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (i + 1 >= args.size()) return fail("studio: " + a + " needs a value\n" + usage);
        const std::string& v = args[++i];
        if (a == "--asset") o.asset = v;
        else if (a == "--character") o.character = v;
        else if (a == "--clip") o.clip = v;
        else if (a == "--out") o.out = v;
        else return fail("studio: unknown option " + a + "\n" + usage);
    }
    if (o.asset.empty() || o.character.empty() || o.out.empty()) return fail(std::string("studio: ") + usage);
    o.page_dir = share_path("PNEUMA_STUDIO_DIR", "studio");
    baker::StudioResult r;
    if (baker::Status s = baker::write_studio(o, r); !s) return fail(s.message());
    std::printf("wrote the breath studio into %s/ (%zu files); serve it with scripts/demo-view.sh %s\n", o.out.c_str(),
                r.written.size(), o.out.c_str());
    for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
    return 0;
}

}  // namespace pneuma::tool
