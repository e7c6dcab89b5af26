// pneuma_character_figures MODEL.pnml [WORK_DIR]: bakes MODEL onto the default body, the
// characters of ../shared/data and the variants the tests generate, measures each on its own
// mesh (character_figures.hpp) and prints the table of docs/characters.md.
#include <cstdio>
#include <filesystem>
#include <string>

#include "character_figures.hpp"
#include "pneuma/baker/learned_view.hpp"

int main(int argc, char** argv) {
    using namespace pneuma;
    if (argc < 2) {
        std::fprintf(stderr, "usage: pneuma_character_figures MODEL.pnml [WORK_DIR]\n");
        return 2;
    }
    baker::BreathingModelView model;
    if (baker::Status s = baker::load_model_view(argv[1], model); !s) {
        std::fprintf(stderr, "%s\n", s.message().c_str());
        return 1;
    }
    const std::string dir = argc > 2 ? argv[2] : (std::filesystem::temp_directory_path() / "pneuma_character_figures").string();
    std::vector<std::string> missing;
    const auto chars = test::make_test_characters(PNEUMA_SHARED_DATA, dir, &missing);
    for (const std::string& m : missing) std::fprintf(stderr, "not measured (absent): %s\n", m.c_str());
    std::vector<test::CharacterFigures> rows;
    rows.push_back(test::measure_template(model, {}));
    std::fprintf(stderr, "%s: %.1f s\n", rows.back().name.c_str(), rows.back().seconds);
    for (const auto& c : chars) {
        rows.push_back(test::measure_character(model, c, {}));
        std::fprintf(stderr, "%s: %s%.1f s\n", c.name.c_str(), rows.back().error.empty() ? "" : (rows.back().error + "; ").c_str(),
                     rows.back().seconds);
    }
    std::printf("%s", test::figures_table(rows).c_str());
    return 0;
}
