// The one CSV reader (core/csv.hpp): the split of a text into header and rows with each
// row's line, the cells of a line, the numbers a cell may hold, and a file that cannot be
// read. Read back through it: a grandis dem run's series.csv is tested by the subcommands'
// tests (fit, report, fields, plot, study) and Python's.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <grandis/core/csv.hpp>

using grandis::csv_cells;
using grandis::csv_number;
using grandis::csv_split;

TEST_CASE("csv_cells splits at every comma, keeping empty cells") {
    CHECK(csv_cells("a,b,c") == std::vector<std::string>{"a", "b", "c"});
    CHECK(csv_cells("a,,b,") == std::vector<std::string>{"a", "", "b", ""});
    CHECK(csv_cells("") == std::vector<std::string>{""});
    CHECK(csv_cells(",") == std::vector<std::string>{"", ""});
}

TEST_CASE("csv_split: the header, the rows and their lines; CR, empty lines and comments") {
    const auto t = csv_split("t_s,phase,M_kg\r\n0,settling,1\n\n0.01,discharging,0.5\r\n0.02,done,0");
    CHECK(t.header == std::vector<std::string>{"t_s", "phase", "M_kg"});
    REQUIRE(t.rows.size() == 3);
    CHECK(t.rows[1] == std::vector<std::string>{"0.01", "discharging", "0.5"});
    CHECK(t.lines == std::vector<std::size_t>{2, 4, 5});  // the empty line 3 is skipped
    CHECK(t.column("phase") == std::size_t{1});
    CHECK(!t.column("Q").has_value());
    CHECK(t.has("M_kg"));
    // a short or long row is kept as written: the caller checks the cells
    const auto ragged = csv_split("a,b\n1\n1,2,3\n");
    CHECK(ragged.rows[0].size() == 1);
    CHECK(ragged.rows[1].size() == 3);
    // comments: off, a '#' line is a row (or the header); on, it is skipped wherever it is
    const std::string text = "# written by grandis\na,b\n# a note\n1,2\n";
    CHECK(csv_split(text).header == std::vector<std::string>{"# written by grandis"});
    const auto c = csv_split(text, {true});
    CHECK(c.header == std::vector<std::string>{"a", "b"});
    REQUIRE(c.rows.size() == 1);
    CHECK(c.lines[0] == 4);
    // no text: no header
    CHECK(csv_split("").header.empty());
    CHECK(csv_split("").rows.empty());
}

TEST_CASE("csv_number: a whole cell, finite unless nan is allowed") {
    CHECK(csv_number("1.5") == 1.5);
    CHECK(csv_number("-2e-3") == -2e-3);
    CHECK(csv_number("0.029999999999999999") == 0.03);  // the nearest double, as strtod gives it
    for (const char* bad : {"", " 1", "+1", "1 ", "1x", "abc", "1e400", "0x10", "1,5"}) {
        INFO(bad);
        CHECK(!csv_number(bad).has_value());
    }
    CHECK(!csv_number("nan").has_value());
    CHECK(!csv_number("inf").has_value());
    REQUIRE(csv_number("nan", true).has_value());
    CHECK(std::isnan(*csv_number("nan", true)));
    CHECK(std::isnan(*csv_number("-nan", true)));
    CHECK(*csv_number("-inf", true) == -std::numeric_limits<double>::infinity());
}

TEST_CASE("csv_read: a file's table; a file that cannot be read is an io_error naming it") {
    const std::string path = "/tmp/grandis_test_csv_read.csv";
    {
        std::ofstream f(path);
        f << "x_m,y_m\n1,2\n3,4\n";
    }
    const auto t = grandis::csv_read(path);
    CHECK(t.rows.size() == 2);
    CHECK(*csv_number(t.rows[1][1]) == 4.0);
    std::remove(path.c_str());
    CHECK_THROWS_WITH_AS((void)grandis::csv_read("/nonexistent/grandis.csv"),
                         doctest::Contains("cannot read /nonexistent/grandis.csv: No such file"), grandis::io_error);
}
