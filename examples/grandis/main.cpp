// The grandis program: `grandis <subcommand> [flags]`. Subcommands register themselves
// (see cli.hpp); `grandis --help` lists them.
#include <algorithm>
#include <iostream>
#include <string>

#include "cli.hpp"

#include <grandis/core/version.hpp>

int main(int argc, char** argv) {
    auto& commands = grandis::cli::registry();
    std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
    auto usage = [&](std::ostream& os) {
        os << "usage: grandis <subcommand> [flags]   (grandis <subcommand> --help for its flags)\n"
              "       grandis --version                 (prints grandis " GRANDIS_VERSION_STRING ")\n\nsubcommands:\n";
        for (const auto& c : commands) os << "  " << c.name << std::string(c.name.size() < 12 ? 12 - c.name.size() : 1, ' ') << c.summary << "\n";
    };
    if (argc < 2) {
        usage(std::cerr);
        return 2;
    }
    const std::string name = argv[1];
    if (name == "--version") {
        std::cout << "grandis " GRANDIS_VERSION_STRING "\n";
        return 0;
    }
    if (name == "--help" || name == "-h" || name == "help") {
        usage(std::cout);
        return 0;
    }
    for (const auto& c : commands)
        if (c.name == name) return c.run(argc - 1, argv + 1);
    std::cerr << "grandis: unknown subcommand '" << name << "'\n";
    usage(std::cerr);
    return 2;
}
