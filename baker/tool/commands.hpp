// pneuma-bake subcommands. Each lives in its own cmd_*.cpp and is listed in main.cpp;
// every command is a thin layer over a pneuma::baker library call.
#pragma once

#include <string>
#include <vector>

namespace pneuma::tool {

using Args = std::vector<std::string>;

struct Command {
    const char* name;
    const char* summary;
    const char* usage;
    int (*run)(const Args& args);  // args after the command name; returns the exit code
};

int cmd_info(const Args& args);
int cmd_clip(const Args& args);
int cmd_breath(const Args& args);
int cmd_synth(const Args& args);
int cmd_render(const Args& args);
int cmd_learn(const Args& args);
int cmd_compact(const Args& args);
int cmd_reconstruct(const Args& args);
int cmd_preview(const Args& args);
int cmd_bake(const Args& args);
int cmd_demo(const Args& args);

// Prints "pneuma-bake: <message>" to stderr and returns exit code 1.
int fail(const std::string& message);

}  // namespace pneuma::tool
