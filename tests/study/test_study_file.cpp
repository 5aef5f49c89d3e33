// The study file (study/study_file.hpp): every field's bad value is refused naming the
// file, the line, the field, the value and the valid range; the statements' errors name
// their line; a good file gives its geometries with the defaults, seeds and piston masses.
// The kernel's own checks (Poisson ratio, friction, a piston too heavy for the contacts)
// come from study_run, naming the line and the study file's field.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <grandis/study/scheduler.hpp>
#include <grandis/study/study_file.hpp>

namespace {

namespace fs = std::filesystem;
using namespace grandis;

fs::path write_file(const std::string& name, const std::string& text) {
    const fs::path dir = fs::temp_directory_path() / "grandis-test-study-file";
    fs::create_directories(dir);
    const fs::path f = dir / name;
    std::ofstream(f) << text;
    return f;
}

// The error a study file gives (parse and, when `build`, the tasks' checks).
study::study_file_error error_of(const std::string& text, bool build = false) {
    const auto f = write_file("bad.study", text);
    try {
        auto parsed = study::parse_study_file(f.string());
        if (build) study::study_run run(std::move(parsed), fs::temp_directory_path(), {});
    } catch (const study::study_file_error& e) {
        return e;
    }
    FAIL("no error for: " << text);
    return study::study_file_error("", 0, "", "");
}

}  // namespace

TEST_CASE("a good study file: defaults, geometries, seeds, pressures as piston masses") {
    const auto f = write_file("good.study",
                              "# comment\n"
                              "defaults d=0.001 rho=2500 grains=8000 seeds=1,2,3\n"
                              "geometry g12 Ds=0.012 Do=0.006   # the reference\n"
                              "pressures 0 1e3\n"
                              "masses 0.5\n"
                              "geometry g8 Ds=0.008 Do=0.006 seeds=7 energy_balance=off\n"
                              "masses 0.1\n");
    const auto s = study::parse_study_file(f.string());
    REQUIRE(s.geometries.size() == 2);
    const auto& g = s.geometries[0];
    CHECK(g.name == "g12");
    CHECK(g.line == 3);
    CHECK(g.cfg.grains == 8000);
    CHECK(g.cfg.physics.silo.silo_diameter == 0.012);
    CHECK(g.seeds == std::vector<std::uint64_t>{1, 2, 3});
    REQUIRE(g.masses.size() == 3);
    const double area = std::numbers::pi / 4 * 0.012 * 0.012;
    CHECK(g.masses[1] == rel(1e3 * area / g.cfg.physics.gravity).epsilon(1e-14));
    CHECK(g.masses[2] == 0.5);
    CHECK(g.mass_lines == std::vector<int>{4, 4, 5});
    CHECK(s.geometries[1].seeds == std::vector<std::uint64_t>{7});
    CHECK(!s.geometries[1].cfg.energy_balance);
}

TEST_CASE("each field's bad value names the line, the field, the value and the valid range") {
    struct bad {
        std::string field, value, range;
    };
    const std::vector<bad> cases{
        {"Ds", "-0.012", "(0, inf) m"},          {"Do", "0", "(0, inf) m"},
        {"d", "-1", "(0, inf) m"},               {"rho", "0", "(0, inf) kg/m^3"},
        {"Y", "-7e7", "(0, inf) Pa"},            {"dt", "-1e-6", "[0, inf) s (0: the recommended step of the heaviest piston)"},
        {"t_max", "-1", "[0, inf) s (0: until emptied or clogged, at most 600 s)"},
        {"sample_interval", "0", "(0, inf) s"},  {"ke_threshold", "-1", "(0, inf) J"},
        {"stall_time", "0", "(0, inf) s"},       {"settle_max_time", "-2", "(0, inf) s"},
        {"load_overlap_fraction", "0", "(0, inf) (fraction of d)"},
        {"piston_end_height", "-0.001", "[0, inf) m (0: off)"},
        {"grains", "0", "integers in [1, 5e7]"}, {"grains", "2.5", "integers in [1, 5e7]"},
        {"grains", "1e8", "integers in [1, 5e7]"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.field);
        CAPTURE(c.value);
        const auto e = error_of("geometry g Ds=0.012 Do=0.006\nmasses 0\ndefaults " + c.field + "=" + c.value + "\ngeometry h Ds=0.01 Do=0.005\nmasses 0\n");
        CHECK(e.line() == 3);
        CHECK(e.field() == c.field);
        const std::string what = e.what();
        CHECK(what.find("bad.study:3: field " + c.field + " = ") != std::string::npos);
        CHECK(what.find(" is invalid: valid range is " + c.range) != std::string::npos);
    }
    // a value that is no number names the field and the text
    const auto nan = error_of("defaults rho=heavy\ngeometry g Ds=0.012 Do=0.006\nmasses 0\n");
    CHECK(nan.line() == 1);
    CHECK(nan.field() == "rho");
    CHECK(std::string(nan.what()).find("field rho = 'heavy' is not a finite number") != std::string::npos);
    // the negative value is shown as written (10 significant digits)
    CHECK(std::string(error_of("geometry g Ds=-0.012 Do=0.006\nmasses 0\n").what()) ==
          write_file("bad.study", "").string() + ":1: field Ds = -0.012 is invalid: valid range is (0, inf) m");
}

TEST_CASE("seeds, energy_balance, pressures and masses: their values and ranges") {
    auto message = [](const std::string& text) { return std::string(error_of(text).what()); };
    CHECK(message("geometry g Ds=0.012 Do=0.006 seeds=1,x\nmasses 0\n").find(":1: field seeds: 'x' in '1,x' is not a non-negative integer: valid range is [0, 2^64 - 1]") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006 seeds=-1\nmasses 0\n").find("field seeds: '-1'") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006 seeds=2,2\nmasses 0\n").find("field seeds: seed 2 is listed twice") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006 energy_balance=maybe\nmasses 0\n").find("field energy_balance = 'maybe' is invalid: valid values are on, off") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006\npressures -5\n").find(":2: field pressures = -5 is invalid: valid range is [0, inf) Pa (0: free discharge)") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006\nmasses 1 -0.5\n").find(":2: field masses = -0.5 is invalid: valid range is [0, inf) kg (0: free discharge)") != std::string::npos);
    CHECK(message("geometry g Ds=0.012 Do=0.006\nmasses 0.5\nmasses 0.5\n").find(":3: masses 0.5: the piston mass 0.5 kg of geometry 'g' is already listed on line 2") != std::string::npos);
}

TEST_CASE("the statements' errors name their line") {
    auto at = [](const std::string& text, int line, const std::string& needle) {
        const auto e = error_of(text);
        CAPTURE(text);
        CAPTURE(e.what());
        CHECK(e.line() == line);
        CHECK(std::string(e.what()).find(needle) != std::string::npos);
    };
    at("geometry g Ds=0.012 Do=0.006 Ds=0.01\nmasses 0\n", 1, "field Ds is given twice on this line");
    at("geometry g Ds=0.012 Do=0.006 colour=red\nmasses 0\n", 1, "unknown field 'colour'");
    at("geometry g Ds=0.012 Do=0.006 Do\nmasses 0\n", 1, "'Do' is not key=value");
    at("# x\nmasses 0\n", 2, "'masses' before the first 'geometry' line");
    at("geometry g Ds=0.012 Do=0.006\nmasses\n", 2, "'masses' lists no value");
    at("geometry Ds=0.012\n", 1, "'geometry' needs a name first");
    at("geometry g/1 Ds=0.012 Do=0.006\n", 1, "geometry name 'g/1': only letters, digits");
    at("geometry g Ds=0.012 Do=0.006\nmasses 0\ngeometry g Ds=0.01 Do=0.005\n", 3, "geometry name 'g' is already used on line 1");
    at("geometry g Ds=0.012 Do=0.006\nmasses 0\nsilo big\n", 3, "unknown keyword 'silo'");
    at("geometry g Ds=0.012 Do=0.006\n", 1, "geometry 'g' has no 'pressures' or 'masses' line");
    const auto none = error_of("# nothing\n");
    CHECK(none.line() == 0);
    CHECK(std::string(none.what()).find("no 'geometry' line: the study has no point") != std::string::npos);
    // a token echoed in a message is cut to 60 characters
    const auto long_name = error_of("geometry " + std::string(100, 'x') + "/ Ds=0.012\n");
    CHECK(std::string(long_name.what()).find(std::string(57, 'x') + "...'") != std::string::npos);
    // a file that cannot be read
    try {
        (void)study::parse_study_file("/nonexistent/x.study");
        FAIL("no error");
    } catch (const study::study_file_error& e) {
        CHECK(e.unreadable());
        CHECK(std::string(e.what()) == "cannot read the study file '/nonexistent/x.study'");
    }
}

TEST_CASE("the kernel's checks of every point name the line and the study file's field") {
    // a Poisson ratio out of range: the geometry's line
    auto e = error_of("geometry g Ds=0.012 Do=0.006 nu=0.7\nmasses 0\n", true);
    CHECK(e.line() == 1);
    CHECK(e.field() == "nu");
    CHECK(std::string(e.what()).find(":1: geometry 'g', piston mass 0 kg: nu = 0.7 is invalid: valid range is") != std::string::npos);
    // friction below 0
    e = error_of("geometry g Ds=0.012 Do=0.006 mu_wall=-0.5\nmasses 0\n", true);
    CHECK(e.field() == "mu_wall");
    // a piston too heavy for the contacts of the default material: the line of its mass
    e = error_of("geometry g12 Ds=0.012 Do=0.006\nmasses 0.5\nmasses 50\n", true);
    CHECK(e.line() == 3);
    CHECK(std::string(e.what()).find(":3: geometry 'g12', piston mass 50 kg: piston mass (from pressures/masses) = 50 is invalid: valid range is [0, ") != std::string::npos);
}
