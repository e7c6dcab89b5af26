// pneuma-bake render: pictures of the template, subjects and breathing (pneuma/baker/pictures.hpp).
#include <cstdio>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/pictures.hpp"
#include "template_arg.hpp"

namespace pneuma::tool {

Runner cmd_render(CLI::App& app) {
    app.description(
        "PNG pictures: template, subjects, chest vs stomach inhale\n\n"
        "Renders the body template (its SCAPE parts and chest / stomach regions), a line-up of shape-space subjects\n"
        "(alternating male and female) and heat maps of chest and stomach breathing at full inhale, as PNG files in\n"
        "the output folder, and prints their paths. A progress bar on stderr.\n");
    struct Args {
        baker::PictureOptions opt;
        std::string out, template_path;
        bool quiet = false;
    };
    auto a = std::make_shared<Args>();
    app.add_option("--out", a->out, "folder for the PNG files (created if missing)")->type_name("DIR")->required();
    add_template_option(app, a->template_path);
    app.add_option("--seed", a->opt.seed, "which shape-space subjects the line-up shows")->type_name("S")->check(at_least(0));
    app.add_option("--subjects", a->opt.subjects, "line-up size")->type_name("N")->check(in_range(1, 12));
    app.add_option("--height", a->opt.height_px, "picture height (pixels)")->type_name("PX")->check(in_range(200, 4000));
    app.add_flag("--quiet", a->quiet, "no progress bar");
    return [a] {
        ProgressBar bar;
        if (!a->quiet) ProgressBar::draw(&bar, 0.f, "template");
        baker::RiggedBody loaded;
        const baker::RiggedBody* tmpl = nullptr;
        if (baker::Status s = load_template_arg(a->template_path, loaded, tmpl); !s) return fail("render: " + s.message());
        if (!a->quiet) a->opt.progress = {&ProgressBar::draw, &bar};
        std::vector<std::string> files;
        if (baker::Status s = baker::write_pictures(*tmpl, a->opt, a->out, &files); !s) return fail(s.message());
        for (const std::string& f : files) std::printf("%s\n", f.c_str());
        return 0;
    };
}

}  // namespace pneuma::tool
