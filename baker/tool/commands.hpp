// pneuma-bake subcommands. Each lives in its own cmd_*.cpp and is listed in main.cpp; every
// command is a thin layer over a pneuma::baker library call. A command declares its options on
// its CLI11 subcommand (the first line of its description is the summary in the command list,
// the rest the paragraph at the top of its --help) and returns the runner that does the work
// with the parsed values.
#pragma once

#include <string>

#include "command_line.hpp"

namespace pneuma::tool {

struct Command {
    const char* name;
    Runner (*setup)(CLI::App& sub);
};

Runner cmd_info(CLI::App& sub);
Runner cmd_clip(CLI::App& sub);
Runner cmd_breath(CLI::App& sub);
Runner cmd_synth(CLI::App& sub);
Runner cmd_render(CLI::App& sub);
Runner cmd_learn(CLI::App& sub);
Runner cmd_compact(CLI::App& sub);
Runner cmd_reconstruct(CLI::App& sub);
Runner cmd_preview(CLI::App& sub);
Runner cmd_bake(CLI::App& sub);
Runner cmd_demo(CLI::App& sub);
Runner cmd_studio(CLI::App& sub);

// Prints "pneuma-bake: <message>" to stderr and returns exit code 1.
int fail(const std::string& message);

}  // namespace pneuma::tool
