// A scratch directory for a test (mkdtemp under the system temp folder), removed with its
// contents when the test ends.
#pragma once

#include <doctest/doctest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace pneuma_test {

struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const char* prefix = "pneuma-test") {
        std::string t = (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
        REQUIRE(::mkdtemp(t.data()));
        path = t;
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    // The path of `name` inside the directory.
    std::string operator/(const std::string& name) const { return (path / name).string(); }
    // Writes `bytes` to `name` inside the directory; returns its path.
    std::string write(const std::string& name, const std::string& bytes) const {
        const std::string p = *this / name;
        std::ofstream(p, std::ios::binary) << bytes;
        return p;
    }
};

}  // namespace pneuma_test
