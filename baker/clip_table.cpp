// Delimited numeric text (CSV, TSV, semicolons, blanks; decimal points or commas) with errors
// that name the line.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>

#include "pneuma/baker/clip.hpp"

namespace pneuma::baker {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace((unsigned char)s.front())) s.remove_prefix(1);
    while (!s.empty() && std::isspace((unsigned char)s.back())) s.remove_suffix(1);
    if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) s = s.substr(1, s.size() - 2);
    return s;
}

std::vector<std::string_view> split(std::string_view line, char delim) {
    std::vector<std::string_view> cells;
    if (delim == ' ') {
        size_t i = 0;
        while (i < line.size()) {
            while (i < line.size() && std::isspace((unsigned char)line[i])) ++i;
            if (i >= line.size()) break;
            size_t j = i;
            while (j < line.size() && !std::isspace((unsigned char)line[j])) ++j;
            cells.push_back(line.substr(i, j - i));
            i = j;
        }
        return cells;
    }
    size_t start = 0;
    for (size_t i = 0; i <= line.size(); ++i) {
        if (i == line.size() || line[i] == delim) {
            cells.push_back(trim(line.substr(start, i - start)));
            start = i + 1;
        }
    }
    return cells;
}

enum class Num { ok, empty, not_number, not_finite };

// A number with '.' or, when `decimal` is ',', a decimal comma ("0,25"; "1.5" is still read).
Num parse_number(std::string_view cell, char decimal, double& out) {
    cell = trim(cell);
    if (cell.empty()) return Num::empty;
    std::string s(cell);
    if (decimal == ',') {
        if (s.find(',') != std::string::npos && s.find('.') != std::string::npos) return Num::not_number;  // 1.234,5
        std::replace(s.begin(), s.end(), ',', '.');
    }
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') return Num::not_number;
    if (!std::isfinite(out)) return Num::not_finite;
    return Num::ok;
}

// How many of `lines` (the first data lines) read as `delim`-separated numbers with decimal
// mark `decimal`, all with the cell count of the first of them.
size_t lines_read(const std::vector<std::string_view>& lines, char delim, char decimal) {
    size_t count = 0, good = 0;
    for (size_t i = 0; i < lines.size(); ++i) {
        const std::vector<std::string_view> cells = split(lines[i], delim);
        if (i == 0) count = cells.size();
        bool ok = cells.size() == count;
        for (size_t c = 0; c < cells.size() && ok; ++c) {
            double v;
            ok = parse_number(cells[c], decimal, v) == Num::ok;
        }
        good += ok;
    }
    return count > 0 ? good : 0;
}

// Delimiter and decimal mark: of TAB, ';', ',' and blanks (with '.', then ','), the one that
// reads the most sample lines, the earlier on a tie; a delimiter absent from them is not
// tried. Semicolon and TAB come before ',' because files that use them often write decimal
// commas. A bad cell in the sample then fails on its own line, not on the format.
void choose_format(const std::vector<std::string_view>& sample, char& delim, char& decimal) {
    auto present = [&](char d) {
        for (std::string_view l : sample)
            if (l.find(d) != std::string_view::npos) return true;
        return false;
    };
    size_t best = 0;
    delim = present('\t') ? '\t' : present(';') ? ';' : present(',') ? ',' : ' ';
    decimal = '.';
    for (char d : {'\t', ';', ',', ' '}) {
        if (d != ' ' && !present(d)) continue;
        for (char m : {'.', ','}) {
            if (m == d || (m == ',' && !present(','))) continue;
            const size_t n = lines_read(sample, d, m);
            if (n > best) best = n, delim = d, decimal = m;
        }
    }
}

}  // namespace

Status parse_table(std::string_view text, const std::string& name, Table& out) {
    out = Table{};
    if (text.size() >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB && (unsigned char)text[2] == 0xBF)
        text.remove_prefix(3);  // UTF-8 byte order mark
    // Collect the meaningful lines with their numbers; '#' lines are kept as comments.
    std::vector<std::pair<uint32_t, std::string_view>> lines;
    uint32_t number = 0;
    size_t at = 0;
    while (at <= text.size()) {
        size_t nl = text.find('\n', at);
        if (nl == std::string_view::npos) nl = text.size();
        std::string_view line = text.substr(at, nl - at);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        ++number;
        const std::string_view t = trim(line);
        if (!t.empty() && t.front() == '#') out.comments.emplace_back(t.substr(1));
        else if (!t.empty()) lines.emplace_back(number, line);
        if (nl == text.size()) break;
        at = nl + 1;
    }
    if (lines.empty()) return Status::error(name + ": the file is empty (no data lines)");

    // Delimiter and decimal mark from the first data lines (the first line may be a header).
    std::vector<std::string_view> sample;
    for (size_t i = lines.size() > 1 ? 1 : 0; i < lines.size() && sample.size() < 20; ++i) sample.push_back(lines[i].second);
    choose_format(sample, out.delimiter, out.decimal);
    const std::string_view first = lines.front().second;
    std::vector<std::string_view> cells = split(first, out.delimiter);
    bool header = false;
    for (std::string_view c : cells) {
        double v;
        if (parse_number(c, out.decimal, v) == Num::not_number) header = true;
    }
    size_t row0 = 0;
    if (header) {
        for (std::string_view c : cells) out.names.emplace_back(trim(c));
        row0 = 1;
    }
    const size_t ncols = cells.size();
    if (ncols == 0) return Status::error(name + ":" + std::to_string(lines.front().first) + ": no columns");
    if (lines.size() <= row0) return Status::error(name + ": the file has a header but no data rows");
    out.columns.assign(ncols, {});
    for (auto& c : out.columns) c.reserve(lines.size() - row0);
    out.lines.reserve(lines.size() - row0);
    auto column_label = [&](size_t c) {
        return header ? "column " + std::to_string(c + 1) + " ('" + out.names[c] + "')" : "column " + std::to_string(c + 1);
    };
    for (size_t r = row0; r < lines.size(); ++r) {
        const uint32_t line_no = lines[r].first;
        const std::string where = name + ":" + std::to_string(line_no) + ": ";
        cells = split(lines[r].second, out.delimiter);
        if (cells.size() != ncols)
            return Status::error(where + "expected " + std::to_string(ncols) + " cells, found " + std::to_string(cells.size()));
        for (size_t c = 0; c < ncols; ++c) {
            double v = 0;
            switch (parse_number(cells[c], out.decimal, v)) {
                case Num::ok: break;
                case Num::empty: return Status::error(where + column_label(c) + " is empty");
                case Num::not_number:
                    return Status::error(where + column_label(c) + ": '" + std::string(trim(cells[c])) + "' is not a number");
                case Num::not_finite:
                    return Status::error(where + column_label(c) + ": '" + std::string(trim(cells[c])) +
                                         "' is not a finite number (NaN or infinity)");
            }
            out.columns[c].push_back(v);
        }
        out.lines.push_back(line_no);
    }
    return {};
}

}  // namespace pneuma::baker
