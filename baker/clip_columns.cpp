// Columns, units and kinds by name: which column is time, signal or abdomen belt, and what a
// header cell says about units ("flow (L/min)", "volume_ml") and kind ("Fluss", "RSP").
#include <cstdlib>

#include "clip_internal.hpp"

namespace pneuma::baker::clip_detail {

// Resolves a column given by name (case-insensitive) or 1-based index.
static Status find_column(const Table& t, const std::string& spec, const std::string& what, const std::string& name, int& out) {
    char* end = nullptr;
    const long idx = std::strtol(spec.c_str(), &end, 10);
    if (end != spec.c_str() && *end == '\0') {
        if (idx < 1 || (size_t)idx > t.columns.size())
            return Status::error(name + ": " + what + " column " + spec + " does not exist (the file has " +
                                 std::to_string(t.columns.size()) + " columns)");
        out = (int)idx - 1;
        return {};
    }
    for (size_t c = 0; c < t.names.size(); ++c)
        if (lower(t.names[c]) == lower(spec)) {
            out = (int)c;
            return {};
        }
    std::string names;
    for (const auto& n : t.names) names += (names.empty() ? "" : ", ") + n;
    return Status::error(name + ": no " + what + " column named '" + spec + "' (columns: " + (names.empty() ? "none, no header" : names) + ")");
}

SignalUnit unit_from_name(const std::string& raw) {
    const std::string n = lower(raw);
    if (contains(n, "ml/s") || contains(n, "ml_s") || contains(n, "mlps") || contains(n, "ml/sec")) return SignalUnit::millilitres_per_second;
    if (contains(n, "l/min") || contains(n, "lpm") || contains(n, "l_min") || contains(n, "l/m)")) return SignalUnit::litres_per_minute;
    if (contains(n, "l/s") || contains(n, "lps") || contains(n, "l_s") || contains(n, "l/sec")) return SignalUnit::litres_per_second;
    if (contains(n, "(ml)") || contains(n, "[ml]") || contains(n, "_ml")) return SignalUnit::millilitres;
    if (contains(n, "(l)") || contains(n, "[l]") || (n.size() > 2 && n.compare(n.size() - 2, 2, "_l") == 0)) return SignalUnit::litres;
    if (contains(n, "(v)") || contains(n, "(mv)") || contains(n, "volt") || contains(n, "(au)") || contains(n, "a.u")) return SignalUnit::arbitrary;
    return SignalUnit::automatic;
}

bool is_flow_unit(SignalUnit u) {
    return u == SignalUnit::litres_per_second || u == SignalUnit::litres_per_minute || u == SignalUnit::millilitres_per_second;
}
bool is_volume_unit(SignalUnit u) { return u == SignalUnit::litres || u == SignalUnit::millilitres; }

const char* unit_name(SignalUnit u) {
    switch (u) {
        case SignalUnit::litres_per_second: return "L/s";
        case SignalUnit::litres_per_minute: return "L/min";
        case SignalUnit::millilitres_per_second: return "mL/s";
        case SignalUnit::litres: return "L";
        case SignalUnit::millilitres: return "mL";
        case SignalUnit::arbitrary: return "arbitrary (belt)";
        default: return "?";
    }
}
double unit_to_si(SignalUnit u) {
    switch (u) {
        case SignalUnit::litres_per_minute: return 1.0 / 60.0;
        case SignalUnit::millilitres_per_second:
        case SignalUnit::millilitres: return 1e-3;
        default: return 1.0;
    }
}

SignalKind kind_from_name(const std::string& raw) {
    const std::string n = lower(raw);
    // English, German (Fluss, Volumen), French (flux, débit), Spanish (flujo)
    if (contains(n, "flow") || contains(n, "fluss") || contains(n, "flux") || contains(n, "flujo") || contains(n, "debit") ||
        contains(n, "d\xc3\xa9" "bit"))
        return SignalKind::flow;
    if (contains(n, "vol")) return SignalKind::volume;
    if (contains(n, "rsp") || contains(n, "resp") || contains(n, "belt") || contains(n, "chest") || contains(n, "rib") ||
        contains(n, "thor") || contains(n, "abd") || contains(n, "rip") || contains(n, "imped") || contains(n, "pneumo"))
        return SignalKind::belt;
    return SignalKind::automatic;
}

static bool is_time_name(const std::string& raw) {
    const std::string n = lower(raw);
    return n == "t" || n == "s" || n == "sec" || n == "seconds" || n == "ms" || n.rfind("time", 0) == 0 ||
           n.rfind("zeit", 0) == 0 || n.rfind("temps", 0) == 0 || n.rfind("tiempo", 0) == 0 || n.rfind("tempo", 0) == 0 ||
           n.rfind("timestamp", 0) == 0 || n.rfind("t_", 0) == 0 || n.rfind("t (", 0) == 0;
}

Status choose_columns(const Table& t, const ClipImportOptions& opt, const std::string& name, Columns& out) {
    const bool header = !t.names.empty();
    const size_t ncols = t.columns.size();
    auto label = [&](int c) { return header ? "'" + t.names[(size_t)c] + "'" : "column " + std::to_string(c + 1); };
    int tcol = -1, scol = -1, acol = -1;
    if (!opt.time_column.empty() && lower(opt.time_column) != "none") {
        if (Status s = find_column(t, opt.time_column, "time", name, tcol); !s) return s;
    } else if (opt.time_column.empty()) {
        for (size_t c = 0; c < t.names.size() && tcol < 0; ++c)
            if (is_time_name(t.names[c])) tcol = (int)c;
        if (tcol < 0 && !header && ncols >= 2 && opt.sample_rate_hz <= 0) {
            // A first column that rises nearly everywhere is a clock, even when its printing
            // repeats values or one row steps back (resolve_clock names that line).
            const std::vector<double>& c0 = t.columns[0];
            size_t up = 0, down = 0;
            for (size_t r = 1; r < t.rows(); ++r) up += c0[r] > c0[r - 1], down += c0[r] < c0[r - 1];
            if (t.rows() >= 2 && c0.back() > c0.front() && down * 100 <= t.rows() && up * 2 >= t.rows() - 1) tcol = 0;
        }
    }
    if (!opt.signal_column.empty()) {
        if (Status s = find_column(t, opt.signal_column, "signal", name, scol); !s) return s;
    } else {
        // By name: flow, then volume, then a belt; else the only column left.
        for (SignalKind want : {SignalKind::flow, SignalKind::volume, SignalKind::belt})
            for (size_t c = 0; c < t.names.size() && scol < 0; ++c)
                if ((int)c != tcol && kind_from_name(t.names[c]) == want && !contains(lower(t.names[c]), "abd")) scol = (int)c;
        if (scol < 0) {
            std::vector<int> rest;
            for (size_t c = 0; c < ncols; ++c)
                if ((int)c != tcol) rest.push_back((int)c);
            if (rest.size() == 1) {
                scol = rest[0];
            } else {
                std::string names;
                for (int c : rest) names += (names.empty() ? "" : ", ") + label(c);
                return Status::error(name + ": cannot tell which column holds the signal (" + names +
                                     "): pass --column NAME|INDEX");
            }
        }
    }
    if (!opt.abdomen_column.empty()) {
        if (Status s = find_column(t, opt.abdomen_column, "abdomen belt", name, acol); !s) return s;
    } else {
        for (size_t c = 0; c < t.names.size() && acol < 0; ++c)
            if ((int)c != scol && (int)c != tcol && contains(lower(t.names[c]), "abd")) acol = (int)c;
    }
    if (scol == tcol) return Status::error(name + ": the signal column and the time column are the same");

    out.time = tcol, out.signal = scol, out.abdomen = acol;
    return {};
}

}  // namespace pneuma::baker::clip_detail
