// pneuma-bake render: pictures of the template, subjects and breathing (pneuma/baker/pictures.hpp).
#include <cstdio>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/pictures.hpp"
#include "template_arg.hpp"

namespace pneuma::tool {

int cmd_render(const Args& args) {
    const char* usage =
        "usage: pneuma-bake render --out DIR [--template MESH.obj|.gltf|.glb] [--seed S] [--subjects N] [--height PX] [--quiet]";
    baker::PictureOptions opt;
    std::string out, template_path;
    bool quiet = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        double v = 0;
        auto value = [&]() {
            if (i + 1 >= args.size() || !parse_number(args[i + 1], v)) return false;
            ++i;
            return true;
        };
        if (a == "--out" && i + 1 < args.size()) out = args[++i];
        else if (a == "--template" && i + 1 < args.size()) template_path = args[++i];
        else if (a == "--seed" && value() && v >= 0 && v == (double)(uint64_t)v) opt.seed = (uint64_t)v;
        else if (a == "--subjects" && value() && v >= 1 && v <= 12 && v == (int)v) opt.subjects = (int)v;
        else if (a == "--height" && value() && v >= 200 && v <= 4000 && v == (int)v) opt.height_px = (int)v;
        else if (a == "--quiet") quiet = true;
        else return fail("render: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (out.empty()) return fail(std::string("render: --out DIR is required\n") + usage);
    ProgressBar bar;
    if (!quiet) ProgressBar::draw(&bar, 0.f, "template");
    baker::RiggedBody loaded;
    const baker::RiggedBody* tmpl = nullptr;
    if (baker::Status s = load_template_arg(template_path, loaded, tmpl); !s) return fail("render: " + s.message());
    if (!quiet) opt.progress = {&ProgressBar::draw, &bar};
    std::vector<std::string> files;
    if (baker::Status s = baker::write_pictures(*tmpl, opt, out, &files); !s) return fail(s.message());
    for (const std::string& f : files) std::printf("%s\n", f.c_str());
    return 0;
}

}  // namespace pneuma::tool
