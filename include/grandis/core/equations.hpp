#pragma once
// The paper's equations by label and printed number. grandis' code, outputs and help cite
// the labels of the paper's LaTeX source (`eq-q-inf`); a reader of the arXiv PDF
// (Pugnaloni, Madrid, Darias, arXiv:2509.04368) sees only the printed numbers. This table
// maps one to the other (docs/theory.md's label map gives the same numbers, and CTest
// `equation_numbers` checks that the two agree).
//
//   grandis::equation_number("eq-q-inf")     // 41
//   grandis::equation_ref("eq-q-inf")        // "Eq. (41) [eq-q-inf]"

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>


namespace grandis {

/// One of the paper's equations: its LaTeX label and its number in the printed paper.
struct paper_equation {
    std::string_view label;  ///< the label in the paper's source, e.g. "eq-q-inf"
    int number;              ///< the printed number, e.g. 41
};

/// Every labelled equation that grandis cites, in the paper's order.
inline constexpr std::array<paper_equation, 35> paper_equations{{
    {"eq:scaling", 2},  {"equiv", 3},          {"q-vcm", 4},           {"energy-balance", 5}, {"kinetic-cm2", 7},
    {"kinetic-cm3", 8}, {"k-in", 10},          {"wg", 12},             {"eq:wp1", 15},        {"wp", 16},
    {"wout", 18},       {"elastic", 19},       {"eq:wd1", 20},         {"eq:wcint", 21},      {"eq:vrr", 22},
    {"eq:srt", 23},     {"eq:wd2", 25},        {"eq:wd3", 26},         {"wd", 27},            {"pre-diff", 28},
    {"diff", 29},       {"bernoulli", 30},     {"eq-walterszz", 31},   {"eq-waltersrr", 32},  {"eq-B", 33},
    {"ec-jenike", 34},  {"eq-walters2", 35},   {"eq-walters3", 36},    {"eq-asint-inf", 37},  {"eq-asint-0", 38},
    {"eq-q-asint-inf", 39}, {"eq-q-asint2", 40}, {"eq-q-inf", 41},     {"eq-q-0", 42},        {"eq:shear-stress-cone", 44},
}};

/// The printed number of the equation with this label; std::invalid_argument naming it for
/// a label the table does not have.
inline int equation_number(std::string_view label) {
    for (const auto& e : paper_equations)
        if (e.label == label) return e.number;
    std::string what = "unknown equation label '";
    what += label;
    what += "': not one of grandis::paper_equations (docs/theory.md, label map)";
    throw std::invalid_argument(what);
}

/// "Eq. (N) [label]": the printed number a reader finds in the paper, and the label the code
/// and docs/theory.md use.
inline std::string equation_ref(std::string_view label) {
    std::string out = "Eq. (";
    out += std::to_string(equation_number(label));
    out += ") [";
    out += label;
    out += ']';
    return out;
}

}  // namespace grandis
