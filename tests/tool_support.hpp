// Runs the pneuma-bake tool (PNEUMA_BAKE_EXE), or any command line, from a test: exit code and output.
#pragma once

#include <doctest/doctest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace pneuma_test {

struct ToolRun {
    int code;
    std::string out;
};

// Runs a shell command line: its exit status and its stdout.
inline ToolRun run_shell(const std::string& cmd) {
    FILE* p = popen(cmd.c_str(), "r");
    REQUIRE(p);
    ToolRun r{0, {}};
    std::array<char, 4096> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// `args` go to the shell after the tool's path; stderr is merged into `out` unless merge_stderr
// is false (then it is dropped).
inline ToolRun run_tool(const std::string& args, bool merge_stderr = true) {
    return run_shell(std::string(PNEUMA_BAKE_EXE) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null"));
}

}  // namespace pneuma_test
