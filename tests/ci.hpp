// Skips: a test that cannot run here (../shared/data, a tool or a device missing) says why and
// passes, except under CI=true, where a skip is a failure with the reason printed (CI installs
// everything and has the data, so a skip there means something broke). scripts/skip.sh is the
// same rule for the shell checks.
#pragma once

#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>
#include <string>

namespace pneuma_test {

inline bool in_ci() {
    const char* e = std::getenv("CI");
    return e && std::strcmp(e, "true") == 0;
}

// Reports the skip (MESSAGE), or under CI=true fails the test case (FAIL_CHECK); the caller
// then returns or continues past what it could not check.
inline void skip(const std::string& reason) {
    if (in_ci())
        FAIL_CHECK("CI=true, where a skip is a failure: " << reason);
    else
        MESSAGE("skipped: " << reason);
}

}  // namespace pneuma_test
