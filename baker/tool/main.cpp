// pneuma-bake: the offline command-line tool.
#include <cstdio>
#include <cstring>
#include <exception>

#include "commands.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::tool {

int fail(const std::string& message) {
    std::fprintf(stderr, "pneuma-bake: %s\n", message.c_str());
    return 1;
}

namespace {

const Command kCommands[] = {
    {"info", "print an asset's header, sections and metadata as JSON", "info FILE", &cmd_info},
    {"clip", "import a spirometer/belt recording into a breath clip (--sample: clip to CSV)", "clip IN.csv --out OUT.pnc", &cmd_clip},
    {"breath", "bake procedural breathing into a breath clip", "breath --state S --out OUT.pnc", &cmd_breath},
    {"synth", "write a synthetic breathing-scan corpus (progress bar)", "synth --out DIR [--subjects N ...]", &cmd_synth},
    {"render", "PNG pictures: template, subjects, chest vs stomach inhale", "render --out DIR [--template F]", &cmd_render},
    {"learn", "learn the breathing model from registered scans", "learn CORPUS --out model.pnml", &cmd_learn},
    {"compact", "store a model's components as packed integers (.pnml version 2, a third of the size)",
     "compact MODEL.pnml --out OUT.pnml", &cmd_compact},
    {"reconstruct", "BreathSCAPE mesh for (s, v, gender) from a model", "reconstruct --model M --s S --v V --out mesh.obj", &cmd_reconstruct},
    {"bake", "bake a breathing model onto a character: .pnb, glTF with morph targets, report",
     "bake --model M --character C --out O.pnb", &cmd_bake},
    {"preview", "write the character as the runtime deforms it at (s, v)",
     "preview --asset A --character C --out O", &cmd_preview},
    {"demo", "the whole pipeline: default model (or synth + learn), bake onto two bodies, clip, GLB, HTML report",
     "demo [--out DIR]", &cmd_demo},
};

void usage(FILE* f) {
    std::fprintf(f, "pneuma-bake %d.%d.%d: Pneuma's offline tool\n\nusage: pneuma-bake COMMAND [ARGS...]\n\ncommands:\n",
                 PNEUMA_VERSION_MAJOR, PNEUMA_VERSION_MINOR, PNEUMA_VERSION_PATCH);
    for (const Command& c : kCommands) std::fprintf(f, "  %-28s %s\n", c.usage, c.summary);
}

}  // namespace
}  // namespace pneuma::tool

int main(int argc, char** argv) {
    using namespace pneuma::tool;
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const Command& c : kCommands) {
        if (std::strcmp(argv[1], c.name) != 0) continue;
        try {
            return c.run(Args(argv + 2, argv + argc));
        } catch (const std::bad_alloc&) {
            return fail(std::string(c.name) + ": out of memory");
        } catch (const std::exception& e) {
            return fail(std::string(c.name) + ": " + e.what());
        }
    }
    std::fprintf(stderr, "pneuma-bake: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return 2;
}
