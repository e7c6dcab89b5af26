// The Khronos glTF Validator on files a test wrote (scripts/validate-gltf.sh: npm gltf-validator,
// installed into the build's npm folder on first use): every file must have 0 errors. Where
// node or npm is missing or npm is offline the check is a skip (ci.hpp: a failure under CI=true).
// Needs PNEUMA_VALIDATE_GLTF (the script) and PNEUMA_NPM_DIR defined by the test target.
#pragma once

#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "ci.hpp"
#include "tool_support.hpp"

namespace pneuma_test {

// The script's exit status (0 all valid, 1 errors, 77 could not run) and its output: a summary
// line per file, then each error and warning.
using GltfValidation = ToolRun;

inline GltfValidation run_gltf_validator(const std::vector<std::string>& files) {
    std::string cmd = std::string("bash '") + PNEUMA_VALIDATE_GLTF + "' --npm-dir '" + PNEUMA_NPM_DIR + "'";
    for (const std::string& f : files) cmd += " '" + f + "'";
    return run_shell(cmd + " 2>&1");
}

// CHECKs that every file passes the validator with 0 errors (its report is printed on failure).
inline void check_gltf_valid(const std::vector<std::string>& files) {
    const GltfValidation v = run_gltf_validator(files);
    if (v.code == 77) return skip("glTF validator: " + v.out);
    INFO(v.out);
    CHECK_MESSAGE(v.code == 0, "the Khronos glTF Validator reported errors, or could not run under CI=true (its output above)");
}

}  // namespace pneuma_test
