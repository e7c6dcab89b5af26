// pneuma-bake's help layout and value checks (command_line.hpp).
#include "command_line.hpp"

#include <cmath>
#include <sstream>

namespace pneuma::tool {

namespace {

std::string number(double x) {
    std::ostringstream o;  // 6 significant digits: 0.01, 1024, 1e+06
    o << x;
    return o.str();
}

// CLI11 appends each check's description to the option's type name, ':'-separated; the value
// shown after the option name is the part before the first ':' (type names here have none).
std::pair<std::string, std::string> split_type(const CLI::Option* opt) {
    const std::string t = opt->get_type_name();
    const size_t colon = t.find(':');
    if (colon == std::string::npos) return {t, ""};
    std::string checks = t.substr(colon + 1);
    for (size_t at = 0; (at = checks.find(':', at)) != std::string::npos;) checks.replace(at, 1, ", ");
    return {t.substr(0, colon), checks};
}

// A check on a number: `ok` decides, `bounds` is how help and errors state the condition.
CLI::Validator numeric(std::function<bool(double)> ok, const std::string& bounds, const std::string& outside) {
    return CLI::Validator(
        [ok, outside](std::string& in) -> std::string {
            double x = 0;
            if (!CLI::detail::lexical_cast(in, x)) return in + " is not a number";
            if (!std::isfinite(x)) return in + " is not a finite number";
            return ok(x) ? std::string() : in + " is " + outside;
        },
        bounds);
}

}  // namespace

HelpFormatter::HelpFormatter() { column_width(34); }

std::string HelpFormatter::make_option_opts(const CLI::Option* opt) const {
    if (opt->get_positional()) return opt->get_required() ? " REQUIRED" : "";
    if (opt->get_type_size() == 0) return "";  // a flag
    return " " + split_type(opt).first + (opt->get_required() ? " REQUIRED" : "");
}

std::string HelpFormatter::make_option_desc(const CLI::Option* opt) const {
    std::string extra = opt->get_type_size() == 0 ? "" : split_type(opt).second;
    const auto add = [&extra](const std::string& part) { extra += (extra.empty() ? "" : ", ") + part; };
    if (opt->get_type_size() != 0 && !opt->get_required() && !opt->get_default_str().empty()) add("default " + opt->get_default_str());
    for (const CLI::Option* o : opt->get_needs()) add("needs " + o->get_name());
    for (const CLI::Option* o : opt->get_excludes()) add("not with " + o->get_name());
    return opt->get_description() + (extra.empty() ? "" : " [" + extra + "]");
}

std::string HelpFormatter::make_subcommand(const CLI::App* sub) const {
    std::stringstream out;
    const std::string& d = sub->get_description();
    CLI::detail::format_help(out, sub->get_name(), d.substr(0, d.find('\n')), get_column_width());
    return out.str();
}

CLI::Validator in_range(double lo, double hi) {
    const std::string b = "[" + number(lo) + ", " + number(hi) + "]";
    return numeric([lo, hi](double x) { return x >= lo && x <= hi; }, "in " + b, "outside " + b);
}

CLI::Validator above(double lo) {
    return numeric([lo](double x) { return x > lo; }, "> " + number(lo), "not above " + number(lo));
}

CLI::Validator at_least(double lo) {
    return numeric([lo](double x) { return x >= lo; }, ">= " + number(lo), "below " + number(lo));
}

CLI::Validator finite() {
    return numeric([](double) { return true; }, "", "");
}

void usage_error(const std::string& message) { throw CLI::ValidationError(message); }

}  // namespace pneuma::tool
