// pneuma-bake info: JSON on a good asset, a clear message and exit 1 on a bad one.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "tool_support.hpp"

namespace {
using Run = pneuma_test::ToolRun;
Run run(const std::string& args) { return pneuma_test::run_tool(args); }
}  // namespace

TEST_CASE("pneuma-bake info prints the golden asset as JSON") {
    const Run r = run(std::string("info ") + PNEUMA_TEST_DATA + "/golden_v1.pnb");
    CHECK(r.code == 0);
    CHECK(r.out.find("\"kind\": \"baked\"") != std::string::npos);
    CHECK(r.out.find("\"basis_count\": 4") != std::string::npos);
    CHECK(r.out.find("\"WTAB\"") != std::string::npos);
    CHECK(r.out.find("synthetic-capsule") != std::string::npos);
}

TEST_CASE("pneuma-bake info fails clearly on bad files") {
    const std::string bad = "pneuma_test_bad.pnb";
    {
        std::ifstream in(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnb", std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        bytes[100] ^= 0x40;
        std::ofstream(bad, std::ios::binary) << bytes;
    }
    Run r = run("info " + bad);
    CHECK(r.code == 1);
    CHECK(r.out.find(bad) != std::string::npos);
    CHECK(r.out.find("checksum") != std::string::npos);
    r = run("info /nonexistent/file.pnb");
    CHECK(r.code == 1);
    CHECK(r.out.find("cannot open") != std::string::npos);
    { std::ofstream(bad) << "hello world"; }
    r = run("info " + bad);
    CHECK(r.code == 1);
    CHECK(r.out.find("not a Pneuma asset") != std::string::npos);
    r = run("frobnicate");
    CHECK(r.code == 2);
    std::remove(bad.c_str());
}
