// pneuma-bake preview --asset A.pnb --character C.glb --s S --v V --out posed.obj|.glb
#include <cstdlib>
#include <string>

#include "commands.hpp"
#include "pneuma/baker/preview.hpp"

namespace pneuma::tool {

namespace {
bool parse_float(const std::string& s, float& out) {
    char* end = nullptr;
    out = std::strtof(s.c_str(), &end);
    return end && *end == 0 && !s.empty();
}
}  // namespace

int cmd_preview(const Args& args) {
    const char* usage = "usage: pneuma-bake preview --asset A.pnb --character C.glb|.gltf|.obj [--s S] [--v V] --out OUT.obj|.glb|.gltf";
    std::string asset, character, out;
    baker::PreviewOptions o;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (i + 1 >= args.size()) return fail(std::string("preview: ") + a + " needs a value\n" + usage);
        const std::string& v = args[++i];
        if (a == "--asset") asset = v;
        else if (a == "--character") character = v;
        else if (a == "--out") out = v;
        else if (a == "--s") { if (!parse_float(v, o.s)) return fail("preview: --s: not a number: " + v); }
        else if (a == "--v") { if (!parse_float(v, o.v)) return fail("preview: --v: not a number: " + v); }
        else return fail("preview: unknown option " + a + "\n" + usage);
    }
    if (asset.empty() || character.empty() || out.empty()) return fail(std::string("preview: ") + usage);
    if (baker::Status s = baker::preview_to_file(asset, character, out, o); !s) return fail(s.message());
    return 0;
}

}  // namespace pneuma::tool
