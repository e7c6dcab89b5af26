// The committed golden v1 asset keeps loading with the same results, in every later version.
// Regenerate (only when the golden must change, which for v1 is never): PNEUMA_WRITE_GOLDEN=1.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "support.hpp"

using namespace pneuma_test;

namespace {
const std::string kGolden = std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnb";
const std::string kExpected = std::string(PNEUMA_TEST_DATA) + "/golden_v1_expected.txt";
const float kPoints[][2] = {{0.f, -1.f}, {0.25f, 0.5f}, {0.8f, 2.f}, {1.f, 3.f}};
}  // namespace

TEST_CASE("golden v1 .pnb decodes to the recorded deltas") {
    if (std::getenv("PNEUMA_WRITE_GOLDEN")) {
        pneuma::baker::SyntheticAssetOptions o;
        o.vertex_count = 300;
        o.basis_count = 4;
        o.s_knots = 5;
        o.joint_count = 2;
        o.seed = 2026;
        const auto raw = pneuma::baker::make_synthetic_baked(o);
        std::vector<uint8_t> out;
        REQUIRE(pneuma::baker::write_baked(raw, {}, out));
        REQUIRE(pneuma::baker::write_file_atomic(kGolden, std::span<const uint8_t>(out)));
        pneuma::baker::AlignedBytes b(out.data(), out.size());
        pn_baked baked;
        REQUIRE(pn_baked_load(b.data(), b.size(), &baked) == PN_OK);
        std::ostringstream txt;
        txt.precision(9);
        for (auto& p : kPoints) {
            float w[4];
            pn_weights(&baked, p[0], p[1], w, 4);
            std::vector<float> d(size_t(pn_baked_affected_count(&baked)) * 3);
            pn_set_isa(PN_ISA_SCALAR);
            pn_evaluate_sparse(&baked, w, 4, 0, d.data(), 12, (uint32_t)d.size() / 3);
            pn_set_isa(PN_ISA_AUTO);
            txt << d.size();
            for (float x : d) txt << ' ' << x;
            txt << '\n';
        }
        REQUIRE(pneuma::baker::write_file_atomic(kExpected, txt.str()));
    }
    pneuma::baker::AlignedBytes bytes;
    REQUIRE(pneuma::baker::read_file(kGolden, bytes));
    pn_baked baked;
    REQUIRE(pn_baked_load(bytes.data(), bytes.size(), &baked) == PN_OK);
    CHECK(baked.container.header.version == 1);
    CHECK(pn_baked_vertex_count(&baked) == 300);
    CHECK(pn_baked_basis_count(&baked) == 4);
    CHECK(pn_baked_joint_count(&baked) == 2);
    std::ifstream in(kExpected);
    REQUIRE(in.good());
    for (auto& p : kPoints) {
        size_t n = 0;
        in >> n;
        REQUIRE(n == size_t(pn_baked_affected_count(&baked)) * 3);
        float w[4];
        REQUIRE(pn_weights(&baked, p[0], p[1], w, 4) == PN_OK);
        std::vector<float> d(n);
        REQUIRE(pn_evaluate_sparse(&baked, w, 4, 0, d.data(), 12, (uint32_t)n / 3) == PN_OK);
        double worst = 0;
        for (size_t i = 0; i < n; ++i) {
            double e;
            in >> e;
            worst = std::max(worst, std::fabs(e - d[i]));
        }
        CHECK(worst <= 1e-7);  // any kernel set; the recording is scalar
    }
}
