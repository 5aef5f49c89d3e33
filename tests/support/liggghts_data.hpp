#pragma once
// The Atoms section of a LIGGGHTS data file as write_liggghts_case() writes it (atom_style
// granular: id, type, diameter, density, x, y, z), for the tests of the decks.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace grandis_test {

struct data_atom {
    long id{0};
    int type{0};
    double diameter{0}, density{0}, x{0}, y{0}, z{0};
};

/// Every atom line of the data file's Atoms section, in file order.
inline std::vector<data_atom> read_data_atoms(const std::filesystem::path& data) {
    std::ifstream f(data);
    std::string line;
    bool atoms = false;
    std::vector<data_atom> out;
    while (std::getline(f, line)) {
        if (line == "Atoms") { atoms = true; continue; }
        if (line == "Velocities") break;
        if (!atoms || line.empty()) continue;
        std::istringstream is(line);
        data_atom a;
        if (is >> a.id >> a.type >> a.diameter >> a.density >> a.x >> a.y >> a.z) out.push_back(a);
    }
    return out;
}

} // namespace grandis_test
