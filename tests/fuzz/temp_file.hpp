// For the fuzzers of path-based readers: one private temporary directory per process (removed at
// exit) and a helper that writes the input there under a fixed name.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

inline const std::string& fuzz_temp_dir() {
    static const std::string dir = [] {
        std::string t = (std::filesystem::temp_directory_path() / "pneuma-fuzz-XXXXXX").string();
        if (!::mkdtemp(t.data())) std::abort();
        static std::string keep = t;
        std::atexit([] { std::error_code ec; std::filesystem::remove_all(keep, ec); });
        return t;
    }();
    return dir;
}

// Writes bytes to fuzz_temp_dir()/name and returns the path.
inline std::string fuzz_write_file(const std::string& name, const uint8_t* data, size_t size) {
    const std::string path = fuzz_temp_dir() + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    return path;
}
