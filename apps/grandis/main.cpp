// The grandis program: `grandis <subcommand> [flags]`. Subcommands register themselves
// (see cli.hpp); `grandis --help` lists them.
#include <algorithm>
#include <cstdio>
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
        os << "\nexit status: 0 done; 1 a run or model failed; 2 bad input (flag or file named on stderr, nothing on\n"
              "stdout); 3 a file or stdout could not be written (named on stderr; no partial file is left under its\n"
              "name); 128 + N stopped by signal N (grandis dem, grandis study: state saved, see --restart)\n";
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
        if (c.name == name) {
            const int status = c.run(argc - 1, argv + 1);
            // The results on stdout are output too: a failed write (a full disk, a closed
            // pipe) is an I/O failure, not a success.
            const bool written = static_cast<bool>(std::cout.flush()) && std::fflush(stdout) == 0 && !std::ferror(stdout);
            if (!written && status == 0) {
                std::cerr << "grandis " << name << ": cannot write the output to stdout\n";
                return grandis::cli::exit_io_error;
            }
            return status;
        }
    std::cerr << "grandis: unknown subcommand '" << name << "'\n";
    usage(std::cerr);
    return 2;
}
