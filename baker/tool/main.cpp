// pneuma-bake: the offline command-line tool. The command line is parsed by CLI11; each
// subcommand (cmd_*.cpp) declares its options and runs a library call.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>

#include "commands.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::tool {

int fail(const std::string& message) {
    std::fprintf(stderr, "pneuma-bake: %s\n", message.c_str());
    return 1;
}

namespace {

const Command kCommands[] = {
    {"info", &cmd_info},   {"clip", &cmd_clip},       {"breath", &cmd_breath},          {"synth", &cmd_synth},
    {"render", &cmd_render}, {"learn", &cmd_learn},   {"compact", &cmd_compact},        {"reconstruct", &cmd_reconstruct},
    {"bake", &cmd_bake},   {"preview", &cmd_preview}, {"demo", &cmd_demo},              {"studio", &cmd_studio},
};

const char* kFooter =
    "Run 'pneuma-bake help COMMAND' or 'pneuma-bake COMMAND --help' for a command's options.\n"
    "Exit status: 0 done; 1 the command failed (the message names the file or field and what would fix it);\n"
    "2 a bad command line (the message names the option).";

// CLI11 reads an argument such as "-y" as a (short) option even right after an option that
// takes a value; the axis values of bake --up / --forward are such arguments. No command has
// a -x, -y or -z option, so the pair is joined into "--up=-y" before parsing.
void join_axis_values(std::vector<std::string>& args) {
    for (size_t i = 1; i < args.size(); ++i) {
        const std::string& a = args[i];
        const std::string& prev = args[i - 1];
        if ((a == "-x" || a == "-y" || a == "-z") && prev.rfind("--", 0) == 0 && prev.find('=') == std::string::npos) {
            args[i - 1] = prev + "=" + a;
            args.erase(args.begin() + (long)i);
            --i;
        }
    }
}

// What CLI11 could not place: "unknown option --frobnicate" (the values after an unknown
// option are not named), else "unexpected argument 'x'".
std::string unexpected(const std::vector<std::string>& extra) {
    std::string options, others;
    for (const std::string& a : extra) {
        std::string& list = a.size() > 1 && a[0] == '-' ? options : others;
        list += (list.empty() ? "" : ", ") + a;
    }
    if (!options.empty()) return (options.find(',') == std::string::npos ? "unknown option " : "unknown options ") + options;
    return (others.find(',') == std::string::npos ? "unexpected argument " : "unexpected arguments ") + others;
}

}  // namespace
}  // namespace pneuma::tool

int main(int argc, char** argv) {
    using namespace pneuma::tool;
    char version[96];
    std::snprintf(version, sizeof version, "pneuma-bake %d.%d.%d", PNEUMA_VERSION_MAJOR, PNEUMA_VERSION_MINOR, PNEUMA_VERSION_PATCH);
    CLI::App app(std::string(version) + ": Pneuma's offline tool (learn breathing models, bake them onto characters, "
                 "make breath clips)\n",
                 "pneuma-bake");
    auto formatter = std::make_shared<HelpFormatter>();
    formatter->label("SUBCOMMAND", "COMMAND");
    app.formatter(formatter);
    app.set_help_flag("-h,--help", "print this help and exit");
    app.set_version_flag("--version", version, "print the version and exit");
    app.option_defaults()->always_capture_default();  // help shows each option's default: the library's
    app.require_subcommand(0, 1);
    std::vector<std::pair<CLI::App*, Runner>> runners;
    for (const Command& c : kCommands) {
        CLI::App* sub = app.add_subcommand(c.name)->group("Commands");
        runners.emplace_back(sub, c.setup(*sub));
        sub->footer(sub->get_footer().empty() ? kFooter : sub->get_footer() + "\n" + kFooter);
    }
    std::vector<std::string> names;
    for (const Command& c : kCommands) names.push_back(c.name);
    CLI::App* help = app.add_subcommand("help", "print the help of a command (pneuma-bake help bake), or this list")->group("Commands");
    std::string help_on;
    help->add_option("COMMAND", help_on, "the command")->check(CLI::IsMember(names).description(""));
    app.footer(kFooter);  // after the subcommands, which would inherit it
    const auto print_help = [&](FILE* f) {
        const std::string text = app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal);
        std::fputs(text.c_str(), f);
    };
    if (argc < 2) {
        print_help(stderr);
        return 2;
    }
    const std::string first = argv[1];
    std::string where = "pneuma-bake";  // the command line's subject in error messages
    if (first[0] != '-') {
        if (first != "help" && std::find(names.begin(), names.end(), first) == names.end()) {
            // Said here: CLI11's message would be "argument not expected".
            std::fprintf(stderr, "pneuma-bake: unknown command '%s'\n\n", first.c_str());
            print_help(stderr);
            return 2;
        }
        where += " " + first;
    }
    std::vector<std::string> args(argv + 1, argv + argc);
    join_axis_values(args);
    std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last first
    try {
        app.parse(args);
        if (help->parsed()) {
            if (help_on.empty())
                print_help(stdout);
            else
                std::fputs(app.get_subcommand(help_on)->help(app.get_name()).c_str(), stdout);
            return 0;
        }
        for (auto& [sub, run] : runners) {
            if (!sub->parsed()) continue;
            try {
                return run();
            } catch (const CLI::ParseError&) {
                throw;
            } catch (const std::bad_alloc&) {
                return fail(sub->get_name() + ": out of memory");
            } catch (const std::exception& e) {
                return fail(sub->get_name() + ": " + e.what());
            }
        }
        print_help(stderr);  // options only, no command
        return 2;
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version: to stdout, status 0
        // CLI11 checks the required options before it reports unknown ones; an unknown option is
        // the likelier cause (a misspelt --model), so it is named first.
        std::string message = e.what();
        for (auto& [sub, run] : runners)
            if (sub->parsed() && !sub->remaining().empty()) message = unexpected(sub->remaining());
        std::fprintf(stderr, "%s: %s\nRun '%s --help' for the options.\n", where.c_str(), message.c_str(), where.c_str());
        return 2;
    }
}
