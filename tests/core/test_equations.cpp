// core/equations.hpp: the paper's labels and printed numbers. The table is checked against
// docs/theory.md's label map (whose numbers docs/equation_numbers.py counts from the
// paper's LaTeX source): every label in one is in the other, with the same number.
#include <doctest/doctest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>

#include <grandis/core/equations.hpp>

namespace {
// label -> number from the rows "| `label` (N) | ..." of theory.md's label map
std::map<std::string, int> theory_label_map() {
    std::ifstream f(std::string(GRANDIS_SOURCE_DIR) + "/docs/theory.md");
    REQUIRE(f.good());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string text = ss.str();
    const auto begin = text.find("## Label map"), end = text.find("\n## ", begin + 1);
    REQUIRE(begin != std::string::npos);
    const std::string section = text.substr(begin, end - begin);
    std::map<std::string, int> out;
    const std::regex row(R"(\n\| `([^`]+)` \((\d+)\) \|)");
    for (auto it = std::sregex_iterator(section.begin(), section.end(), row); it != std::sregex_iterator(); ++it)
        out[(*it)[1]] = std::stoi((*it)[2]);
    return out;
}
}  // namespace

TEST_CASE("equations: the table is theory.md's label map") {
    const auto docs = theory_label_map();
    CHECK(docs.size() >= 30);
    for (const auto& e : grandis::paper_equations) {
        INFO(e.label);
        REQUIRE(docs.count(std::string(e.label)) == 1);
        CHECK(docs.at(std::string(e.label)) == e.number);
    }
    for (const auto& [label, number] : docs) {
        INFO(label);
        CHECK(grandis::equation_number(label) == number);
    }
}

TEST_CASE("equations: references and unknown labels") {
    CHECK(grandis::equation_number("eq-q-inf") == 41);
    CHECK(grandis::equation_ref("eq:scaling") == "Eq. (2) [eq:scaling]");
    CHECK_THROWS_WITH_AS(grandis::equation_number("eq-nonexistent"), doctest::Contains("eq-nonexistent"), std::invalid_argument);
    // numbers rise along the paper
    for (std::size_t i = 1; i < grandis::paper_equations.size(); ++i) CHECK(grandis::paper_equations[i].number > grandis::paper_equations[i - 1].number);
}
