// pneuma-bake info FILE: the asset's header, sections and metadata as JSON.
#include <cstdio>

#include "commands.hpp"
#include "pneuma/baker/info.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::tool {

Runner cmd_info(CLI::App& app) {
    app.description(
        "print an asset's header, sections and metadata as JSON\n\n"
        "Reads any Pneuma asset (.pnb baked character, .pnml learned model, .pnc breath clip), checks its\n"
        "checksum and section table as the runtime would, and prints what it holds as JSON on stdout: version,\n"
        "sizes, every section with its offset, and the metadata the baker stored (source files, options, report).\n");
    auto file = std::make_shared<std::string>();
    app.add_option("FILE", *file, "the asset: .pnb, .pnml or .pnc")->required();
    return [file] {
        baker::AlignedBytes bytes;
        if (baker::Status s = baker::read_file(*file, bytes); !s) return fail(s.message());
        std::string json;
        if (baker::Status s = baker::describe_asset(bytes.span(), *file, json); !s) return fail(s.message());
        std::printf("%s\n", json.c_str());
        return 0;
    };
}

}  // namespace pneuma::tool
