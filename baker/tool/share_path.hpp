// Files that ship with pneuma-bake under <prefix>/share/pneuma: found beside its bin/ folder
// (installed: <prefix>/bin/pneuma-bake; build tree: <build>/baker/pneuma-bake and <build>/share).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace pneuma::tool {

// <exe>/../../share/pneuma/<rel> (the exe's folder's parent), or the environment variable `env`
// when it is set and not empty.
inline std::string share_path(const char* env, const std::string& rel) {
    if (const char* e = std::getenv(env); e && *e) return e;
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) return "share/pneuma/" + rel;
    return (exe.parent_path().parent_path() / "share" / "pneuma" / rel).string();
}

}  // namespace pneuma::tool
