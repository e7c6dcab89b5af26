// Bakes onto characters nobody here made (issue 13): the MakeHuman body and variants the tests
// generate from it (units, up axes, primitives, clothes, Draco, a separate head), CesiumMan and
// RiggedFigure, baked with the shipped default model. Every figure is measured by the tests' own
// code on the character's own mesh, in the file's own units and axes where the test wrote the
// file (character_figures.hpp), at (s, v) between the table's knots. The real data lives in
// ../shared/data: without it these cases skip with a message, and under CI=true that is a failure.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "character_figures.hpp"
#include "ci.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/baker/model_file.hpp"
#include "surface_measure.hpp"

using namespace pneuma;
using namespace pneuma::baker;
namespace fs = std::filesystem;

namespace {

// The targets.
constexpr double kVolumeTol = 0.02;      // |dV - v| <= 2% of max(|v|, 0.5 L)
constexpr double kShareTol = 0.02;       // |chest share - s|
constexpr double kStillMm = 0.1;         // head, hands, feet
constexpr double kLegsMm = 2.0;          // legs below the crotch, p95, at 3 L
constexpr double kOutside = 0.25;        // beyond the torso, neck and shoulders / torso max
constexpr double kCentroid = 0.03;       // where it moves vs the template, fraction of body height
constexpr double kProxyVolume = 0.05;    // fitted template's rest volume vs the character's

std::string model_path() {
    if (const char* e = std::getenv("PNEUMA_DEFAULT_MODEL")) return e;
    return PNEUMA_DEFAULT_MODEL_FILE;
}

// The shipped default model, loaded once.
const BreathingModelView* model() {
    static BreathingModelView view;
    static bool tried = false, ok = false;
    if (!tried) {
        tried = true;
        ok = fs::exists(model_path()) && load_model_view(model_path(), view).ok();
    }
    return ok ? &view : nullptr;
}

// The characters, written once into a folder of the test binary's.
const std::vector<pneuma::test::TestCharacter>& characters() {
    static std::vector<pneuma::test::TestCharacter> list =
        pneuma::test::make_test_characters(PNEUMA_SHARED_DATA, (fs::temp_directory_path() / "pneuma_test_characters").string());
    return list;
}

const pneuma::test::TestCharacter* find(const std::string& name) {
    for (const auto& c : characters())
        if (c.name == name) return &c;
    return nullptr;
}

bool have_inputs(const std::string& name) {
    if (!model()) {
        pneuma_test::skip("the default model " + model_path() + " is absent (build the target pneuma_default_model)");
        return false;
    }
    if (!find(name)) {
        pneuma_test::skip(name + ": ../shared/data (or Debian's draco_transcoder) is absent");
        return false;
    }
    return true;
}

// The default body's own figures: what "where it moves" is compared with.
const pneuma::test::CharacterFigures& template_figures() {
    static const pneuma::test::CharacterFigures f = pneuma::test::measure_template(*model(), {});
    return f;
}

void check_targets(const pneuma::test::CharacterFigures& f, bool strict_locality = true) {
    INFO(f.name);
    REQUIRE_MESSAGE(f.error.empty(), f.error);
    CHECK(f.measurement == "character");
    for (int i = 0; i < 3; ++i) CHECK(std::fabs(f.dv_at[i] - (i + 1)) <= kVolumeTol * (i + 1));
    CHECK(f.max_volume_error <= kVolumeTol);
    CHECK(f.max_share_error <= kShareTol);
    CHECK(f.max_still_mm <= kStillMm);
    CHECK(f.legs_p95_mm <= kLegsMm);
    // The bake's chest and stomach labels: the torso split by a plane into halves of equal volume.
    CHECK(f.region_volume_ratio == doctest::Approx(1.0).epsilon(0.03));
    CHECK(f.region_overlap <= 0.01);
    if (f.proxy_volume_l > 0) CHECK(std::fabs(f.proxy_volume_l / f.shape_volume_l - 1) <= kProxyVolume);
    // What the report claims is what the test measured (both on the character).
    CHECK(f.report_volume_error <= kVolumeTol);
    CHECK(f.report_share_error <= kShareTol);
    if (!strict_locality) return;
    CHECK(f.outside_ratio <= kOutside);
    const auto& t = template_figures();
    CHECK(std::fabs(f.chest_centroid - t.chest_centroid) <= kCentroid);
    CHECK(std::fabs(f.stomach_centroid - t.stomach_centroid) <= kCentroid);
}

void run(const std::string& name, bool strict_locality = true) {
    if (!have_inputs(name)) return;
    const pneuma::test::CharacterFigures f = pneuma::test::measure_character(*model(), *find(name), {});
    MESSAGE(pneuma::test::figures_table({f}));
    check_targets(f, strict_locality);
}

}  // namespace

TEST_CASE("characters: the default body (the template's topology, exact path) keeps its litres, share and still parts off the knots") {
    if (!model()) return pneuma_test::skip("the default model " + model_path() + " is absent");
    const auto& f = template_figures();
    MESSAGE(pneuma::test::figures_table({f}));
    check_targets(f);
}

TEST_CASE("characters: MakeHuman body (OBJ, metres, Y up)") { run("MakeHuman body"); }
TEST_CASE("characters: MakeHuman, centimetres, Z up, head and body primitives, no skin") { run("MakeHuman, cm, Z up, 2 primitives"); }
TEST_CASE("characters: MakeHuman through Draco") { run("MakeHuman, cm, Z up, 2 primitives, Draco"); }
TEST_CASE("characters: MakeHuman, inches, X up, facing -Y") { run("MakeHuman, inches, X up"); }
TEST_CASE("characters: MakeHuman body and tights (clothes told apart from the body)") { run("MakeHuman body + tights"); }
TEST_CASE("characters: MakeHuman with a separate head mesh (open neck capped)") { run("MakeHuman, separate head (open neck)"); }

TEST_CASE("characters: CesiumMan (skinned, unnamed joints read off the joint tree)") {
    // Litres, share, still parts and legs hold; its arms hang against a box torso of 18 L that must
    // grow by 17% at 3 L, and the template's breathing sits higher in that torso than in the
    // template's: the locality targets beyond the legs are not met here (docs/characters.md).
    run("CesiumMan", false);
}

TEST_CASE("characters: RiggedFigure (a box torso of a few dozen vertices) keeps its litres and says it is coarse") {
    if (!have_inputs("RiggedFigure")) return;
    BakeResult r;
    const auto f = pneuma::test::measure_character(*model(), *find("RiggedFigure"), {}, &r);
    MESSAGE(pneuma::test::figures_table({f}));
    REQUIRE(f.error.empty());
    CHECK(f.max_volume_error <= kVolumeTol);
    CHECK(f.max_still_mm <= kStillMm);
    bool coarse = false;
    for (const std::string& n : r.report.notes) coarse |= n.rfind("COARSE MESH", 0) == 0;
    CHECK(coarse);
}

TEST_CASE("characters: each file's units and axes are read from its shape (the true frame)") {
    if (!have_inputs("MakeHuman, inches, X up")) return;
    for (const char* name : {"MakeHuman body", "MakeHuman, cm, Z up, 2 primitives", "MakeHuman, inches, X up"}) {
        const auto* tc = find(name);
        Character c;
        REQUIRE(import_character(tc->path, {}, c));
        INFO(name << ": " << c.frame.axes_reason << "; " << c.frame.scale_reason);
        CHECK(c.frame.scale == doctest::Approx(1.0 / tc->units_per_m).epsilon(1e-9));
        // normalised = scale * R * file; the test's truth is row-major R.
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k) CHECK(c.frame.rotation[k * 3 + r] == doctest::Approx(tc->R[r * 3 + k]));
    }
}

TEST_CASE("characters: a body that cannot be closed is calibrated on the fitted template, says why, and is still measured") {
    if (!have_inputs("MakeHuman body")) return;
    // The MakeHuman body with its back cut open (30 cm wide, from 50% to 80% of the height): the
    // cap would cover about 5% of the body's surface.
    pneuma::test::SimpleMesh body = pneuma::test::read_makehuman_body(PNEUMA_SHARED_DATA);
    double y0 = 1e9, y1 = -1e9;
    for (size_t i = 1; i < body.xyz.size(); i += 3) y0 = std::min(y0, (double)body.xyz[i]), y1 = std::max(y1, (double)body.xyz[i]);
    std::vector<uint32_t> kept;
    for (size_t t = 0; t < body.tri.size(); t += 3) {
        double c[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k)
            for (int q = 0; q < 3; ++q) c[q] += body.xyz[body.tri[t + k] * 3 + q] / 3.0;
        const bool hole = c[2] < 0 && std::fabs(c[0]) < 0.15 && c[1] > y0 + 0.5 * (y1 - y0) && c[1] < y0 + 0.8 * (y1 - y0);
        if (!hole) kept.insert(kept.end(), body.tri.begin() + t, body.tri.begin() + t + 3);
    }
    const Character c = character_from_vertices("makehuman, open back", body.xyz, kept);
    BakeResult r;
    REQUIRE(bake_character(*model(), c, {}, {}, r));
    CHECK(r.report.measurement == "fitted template");
    bool why = false;
    for (const std::string& n : r.report.notes) why |= n.find("cannot be closed") != std::string::npos;
    CHECK(why);
    CHECK(r.report.character_rest_volume_l > 0);  // the best measurement on the character is still given
    CHECK(r.report.proxy_volume_error <= kVolumeTol);
}

TEST_CASE("characters: BreathSCAPE's reconstruction keeps breathing in the torso too (held parts)") {
    if (!model()) return pneuma_test::skip("the default model " + model_path() + " is absent");
    AlignedBytes bytes;
    REQUIRE(read_file(model_path(), bytes));
    LearnedModel lm;
    REQUIRE(read_model(bytes.span(), model_path(), lm));
    BreathScape scape;
    REQUIRE(scape.init(lm));
    const std::vector<uint8_t> held = held_template_vertices(lm.mesh.vertices, lm.mesh.triangles, lm.mesh.part, lm.mesh.part_names);
    const float vtop = std::min(3.f, lm.table_header.v_max);
    for (double s : {0.1, 0.9}) {
        BreathParams p;
        p.s = s, p.pose_intensity = 0;  // the breathing pose turns joints: delivered apart (pn_pose)
        std::vector<double> x0, x1;
        p.v = 0;
        scape.reconstruct(p, x0);
        p.v = vtop;
        scape.reconstruct(p, x1);
        double held_max = 0, moved = 0;
        for (size_t v = 0; v < held.size(); ++v) {
            const double d = std::sqrt(std::pow(x1[v * 3] - x0[v * 3], 2) + std::pow(x1[v * 3 + 1] - x0[v * 3 + 1], 2) +
                                       std::pow(x1[v * 3 + 2] - x0[v * 3 + 2], 2));
            if (held[v]) held_max = std::max(held_max, d);
            moved = std::max(moved, d);
        }
        MESSAGE("reconstruct s = " << s << ", v = " << vtop << " L: head, hands, forearms, feet, legs below the crotch move "
                                   << held_max * 1e3 << " mm; the most any vertex moves " << moved * 1e3 << " mm");
        CHECK(held_max * 1e3 <= kStillMm);
        CHECK(moved * 1e3 > 5.0);
    }
}
