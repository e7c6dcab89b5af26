// The pneuma-bake command line on CLI11: the help layout every subcommand shares, value checks
// whose messages print their bounds as written, and named choices bound to enums.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pneuma::tool {

// Runs a subcommand with the values CLI11 parsed into it; returns the exit code.
using Runner = std::function<int()>;

// Help as a technical artist reads it: one line per option, its meaning and unit first, then
// [allowed values, default]; the command list shows the first line of each description.
class HelpFormatter : public CLI::Formatter {
  public:
    HelpFormatter();
    std::string make_option_opts(const CLI::Option* opt) const override;
    std::string make_option_desc(const CLI::Option* opt) const override;
    std::string make_subcommand(const CLI::App* sub) const override;
};

// lo <= x <= hi, x > lo, x >= lo, a finite number. Help shows "in [0, 1]", "> 0", ">= 0"; an
// error names the value and the bounds ("--s: 2 is outside [0, 1]"). CLI::Range prints its
// bounds through std::to_string ("0.000000", and 300 digits for PositiveNumber's maximum).
CLI::Validator in_range(double lo, double hi);
CLI::Validator above(double lo);
CLI::Validator at_least(double lo);
CLI::Validator finite();

// An option choosing one of `choices` by name and storing its value in `var`. Help shows the
// names as the value ("--path auto|exact|transfer") and the name of var's current value as the
// default; anything else fails CLI::IsMember's check, which lists the names.
template <class E>
CLI::Option* add_choice(CLI::App& app, const std::string& name, E& var, std::vector<std::pair<std::string, E>> choices,
                        const std::string& description) {
    std::vector<std::string> names;
    std::string shown, current;
    for (const auto& [n, v] : choices) {
        names.push_back(n);
        shown += (shown.empty() ? "" : "|") + n;
        if (v == var && current.empty()) current = n;
    }
    auto set = [&var, choices](const std::string& s) {
        for (const auto& [n, v] : choices)
            if (n == s) var = v;
    };
    return app.add_option_function<std::string>(name, set, description)
        ->check(CLI::IsMember(names).description(""))
        ->type_name(shown)
        ->default_str(current);
}

// A usage error found after parsing (a combination CLI11 cannot express): exit status 2 and the
// message, as for the errors CLI11 finds.
[[noreturn]] void usage_error(const std::string& message);

}  // namespace pneuma::tool
