// pneuma-bake info FILE: the asset's header, sections and metadata as JSON.
#include <cstdio>

#include "commands.hpp"
#include "pneuma/baker/info.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::tool {

int cmd_info(const Args& args) {
    if (args.size() != 1) return fail("usage: pneuma-bake info FILE");
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(args[0], bytes); !s) return fail(s.message());
    std::string json;
    if (baker::Status s = baker::describe_asset(bytes.span(), args[0], json); !s) return fail(s.message());
    std::printf("%s\n", json.c_str());
    return 0;
}

}  // namespace pneuma::tool
