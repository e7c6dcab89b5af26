// A progress bar on stderr for long pneuma-bake commands (a baker::Progress callback).
#pragma once

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace pneuma::tool {

struct ProgressBar {
    int last = -1;
    bool finished = false;
    std::string stage;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    static bool draw(void* user, float f, const char* stage) {
        ProgressBar& b = *(ProgressBar*)user;
        const int pct = (int)(f * 100.f + 0.5f);
        if (b.finished || (pct == b.last && b.stage == stage)) return true;
        b.finished = pct >= 100;
        b.last = pct;
        b.stage = stage;
        const int width = 30, fill = pct * width / 100;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - b.t0).count();
        std::fprintf(stderr, "\r[%.*s%*s] %3d%%  %6.1f s  %-24s", fill, "##############################", width - fill, "", pct, s, stage);
        if (pct >= 100) std::fprintf(stderr, "\n");
        std::fflush(stderr);
        return true;
    }
};

inline bool parse_number(const std::string& s, double& out) {
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return end && *end == 0 && !s.empty();
}

}  // namespace pneuma::tool
