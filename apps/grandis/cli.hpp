#pragma once
// The `grandis` program's shared machinery: a flag parser bound to variables, the scene
// flags every subcommand shares and the subcommand registry.
// Bad input is reported as one line on stderr naming the flag; the program exits 2 and
// prints nothing on stdout. A file that cannot be written exits 3, naming the file.

#include <cerrno>
#include <charconv>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <grandis/core/equations.hpp>
#include <grandis/core/error.hpp>
#include <grandis/core/files.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/scene_parameters.hpp>
#include <grandis/study/json.hpp>

namespace grandis::cli {

/// A problem with the command line; the message names the flag.
struct usage_error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Flags of the form `--name value` (or `--name=value`) and switches `--name`, each
/// bound to a variable that holds its default.
class options {
public:
    explicit options(std::string program, std::string summary) : program_(std::move(program)), summary_(std::move(summary)) {}

    void add(std::string flag, double& target, std::string unit, std::string help) {
        entries_.push_back({std::move(flag), &target, std::move(unit), std::move(help), format(target)});
    }
    void add(std::string flag, int& target, std::string unit, std::string help) {
        entries_.push_back({std::move(flag), &target, std::move(unit), std::move(help), std::to_string(target)});
    }
    void add(std::string flag, std::uint64_t& target, std::string unit, std::string help) {
        entries_.push_back({std::move(flag), &target, std::move(unit), std::move(help), std::to_string(target)});
    }
    void add(std::string flag, std::string& target, std::string unit, std::string help) {
        entries_.push_back({std::move(flag), &target, std::move(unit), std::move(help), target.empty() ? "none" : target});
    }
    void add_switch(std::string flag, bool& target, std::string help) {
        entries_.push_back({std::move(flag), &target, "", std::move(help), target ? "on" : "off"});
    }

    /// Parses argv[first..argc). Returns false if --help was given (help was printed).
    bool parse(int argc, char** argv, int first = 1) {
        for (int i = first; i < argc; ++i) {
            std::string arg = argv[i];
            if (arg == "--help" || arg == "-h") {
                std::cout << help();
                return false;
            }
            if (arg.rfind("--", 0) != 0) throw usage_error("unexpected argument '" + shown(arg) + "' (flags start with --)");
            std::string name = arg.substr(2), value;
            bool has_value = false;
            if (auto eq = name.find('='); eq != std::string::npos) {
                value = name.substr(eq + 1);
                name = name.substr(0, eq);
                has_value = true;
            }
            entry* e = find(name);
            if (!e) throw usage_error("unknown flag --" + shown(name) + " (see --help)");
            given_.push_back(name);
            if (auto* b = std::get_if<bool*>(&e->target)) {
                if (has_value) throw usage_error("flag --" + name + " takes no value");
                **b = true;
                continue;
            }
            if (!has_value) {
                if (i + 1 >= argc) throw usage_error("flag --" + name + " needs a value");
                // `--csv --json`: the next word is a flag, not the value (negative numbers have one dash)
                if (std::string_view next = argv[i + 1]; next.rfind("--", 0) == 0 && next.size() > 2)
                    throw usage_error("flag --" + name + " needs a value (got the flag " + std::string(next) + ")");
                value = argv[++i];
            }
            assign(*e, value);
        }
        return true;
    }

    /// Whether the flag (without the leading --) was on the command line.
    [[nodiscard]] bool given(std::string_view flag) const {
        for (const auto& g : given_)
            if (g == flag) return true;
        return false;
    }

    /// A flag's bound variable: one of the types add() and add_switch() take.
    using target_ref = std::variant<double*, int*, std::uint64_t*, std::string*, bool*>;

    /// Calls f(flag, unit, target) for every flag in the order they were added (flag
    /// without the leading --; a switch's unit is empty): a subcommand that reads its
    /// flags from a file sets them through their variables before parse().
    template <class F>
    void for_each_flag(F&& f) const {
        for (const auto& e : entries_) f(e.flag, e.unit, e.target);
    }

    [[nodiscard]] std::string help() const {
        std::ostringstream os;
        os << "usage: " << program_ << " [flags]\n" << summary_ << "\n\nflags:\n";
        for (const auto& e : entries_) {
            std::string left = "  --" + e.flag;
            if (!std::holds_alternative<bool*>(e.target)) left += " <" + (e.unit.empty() ? std::string("value") : e.unit) + ">";
            os << std::left << std::setw(30) << left << " " << e.help << " (default: " << e.default_text << ")\n";
        }
        os << "  --help                       this text\n";
        return os.str();
    }

    static std::string format(double v) { return study::format_value(v); }

private:
    struct entry {
        std::string flag;
        target_ref target;
        std::string unit, help, default_text;
    };

    entry* find(const std::string& name) {
        for (auto& e : entries_)
            if (e.flag == name) return &e;
        return nullptr;
    }

    /// A flag's value as an error echoes it: at most 60 characters.
    static std::string shown(const std::string& value) { return value.size() <= 60 ? value : value.substr(0, 57) + "..."; }

    static void assign(entry& e, const std::string& value) {
        if (auto* d = std::get_if<double*>(&e.target)) {
            double v = 0;
            const char* first = value.data();
            const char* last = value.data() + value.size();
            auto [ptr, ec] = std::from_chars(first, last, v);
            if (ec != std::errc() || ptr != last || !std::isfinite(v))
                throw usage_error("flag --" + e.flag + " = '" + shown(value) + "' is not a finite number: valid range is a finite number" +
                                  (e.unit.empty() || e.unit == "1" ? std::string() : " in " + e.unit) + " (the command then checks its range)");
            **d = v;
        } else if (auto* n = std::get_if<int*>(&e.target)) {
            int v = 0;
            auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
            if (ec != std::errc() || ptr != value.data() + value.size())
                throw usage_error("flag --" + e.flag + " = '" + shown(value) + "' is not an integer: valid range is an integer (the command then checks its range)");
            **n = v;
        } else if (auto* u = std::get_if<std::uint64_t*>(&e.target)) {
            std::uint64_t v = 0;
            auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
            if (value.empty() || value[0] == '-' || ec != std::errc() || ptr != value.data() + value.size())
                throw usage_error("flag --" + e.flag + " = '" + shown(value) + "' is invalid: valid range is an integer in [0, 2^64 - 1]");
            **u = v;
        } else if (auto* s = std::get_if<std::string*>(&e.target)) {
            **s = value;
        }
    }

    std::string program_, summary_;
    std::vector<entry> entries_;
    std::vector<std::string> given_;
};

/// API parameter names (as in grandis::invalid_parameter) -> command-line flags: the scene's
/// from its table (core/scene_parameters.hpp), and the inputs that are not scene fields.
inline std::string flag_for_parameter(const std::string& parameter) {
    if (const auto* p = find_scene_parameter(parameter)) return "--" + std::string(p->flag);
    static const std::map<std::string, std::string> others = {
        {"initial_mass", "--M0"}, {"tan_phi", "--mu-wall"}, {"piston_end_height", "--piston-end-height"}};
    auto it = others.find(parameter);
    return it == others.end() ? parameter : it->second;
}

/// Registers the flag of each scene parameter whose `use` has a bit of `uses`, in the
/// table's order, bound to its field of s; after piston_mass, M0 when initial_mass is given.
inline void add_scene_parameter_flags(options& o, scene<double>& s, unsigned uses, double* initial_mass = nullptr) {
    for_each_scene_parameter(s, [&](const scene_parameter& p, double& field) {
        if (!(p.use & uses)) return;
        o.add(std::string(p.flag), field, std::string(p.unit), p.description_text());
        if (p.name == "piston_mass" && initial_mass) o.add("M0", *initial_mass, "kg", "initial mass of grains in the silo");
    });
}

/// The scene flags shared by predict and discharge: every parameter of the theory, and M0 (kg).
inline void add_scene_flags(options& o, scene<double>& s, double& initial_mass) {
    add_scene_parameter_flags(o, s, used_by_theory, &initial_mass);
}

/// The FILE of `--scene FILE` (or `--scene=FILE`) on the command line, if given with a
/// value; empty under --help (the help names the flags' defaults, not the file's). A
/// subcommand reads the file before parse(), so that the flags given override it.
inline std::string scene_argument(int argc, char** argv) {
    std::string path;
    int count = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") return {};
        if (arg.rfind("--scene=", 0) == 0) {
            path = arg.substr(8);
            ++count;
        } else if (arg == "--scene" && i + 1 < argc && std::string_view(argv[i + 1]).rfind("--", 0) != 0) {
            path = argv[++i];
            ++count;
        }
    }
    if (count > 1) throw usage_error("flag --scene: given " + std::to_string(count) + " times; give one file");
    return path;
}

/// `--scene FILE` of predict and discharge: a JSON object with the theory's parameters under
/// their keys (core/scene_parameters.hpp: "Ds", "mu_wall", ...), "M0" (kg) and "closure", the
/// keys `grandis predict --json` prints, so that its output is a scene file. Each key given
/// sets its parameter; the flags on the command line override them. Other keys (a predict
/// output's results) are left aside and named in one note on stderr. A file that cannot be
/// read or is no JSON object, or a parameter that is not a finite number (closure: not
/// "walters" or "hagen") is a usage_error naming the file, the key and the valid range.
/// The JSON object in the file of `--scene` (`path`); a file that cannot be read, is no
/// valid JSON or holds no object is a usage_error naming it, with `expected` as the valid range.
inline nlohmann::json read_scene_json(const std::string& path, const std::string& expected) {
    std::ifstream f(path);
    if (!f) {
        const int err = errno;
        throw usage_error("flag --scene: cannot read '" + path + "' (" + io_reason(err) + ")");
    }
    std::stringstream text;
    text << f.rdbuf();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text.str());
    } catch (const nlohmann::json::parse_error& e) {
        throw usage_error("flag --scene: '" + path + "' is not valid JSON (damaged or truncated: " + std::string(e.what()) +
                          "): valid range is " + expected);
    }
    if (!j.is_object())
        throw usage_error("flag --scene: '" + path + "' holds a JSON " + std::string(j.type_name()) +
                          ", not an object: valid range is " + expected);
    return j;
}

inline void apply_theory_scene_file(const std::string& path, scene<double>& s, double& initial_mass, std::string& closure,
                                    const std::string& program) {
    const nlohmann::json j = read_scene_json(path, "a JSON object of the scene's keys, as grandis predict --json prints");
    auto number = [&](const std::string& key, const nlohmann::json& v) {
        if (!v.is_number() || !std::isfinite(v.get<double>())) {
            std::string shown_value = v.dump();
            if (shown_value.size() > 60) shown_value = shown_value.substr(0, 57) + "...";
            throw usage_error("flag --scene: " + path + ": field \"" + key + "\" = " + shown_value +
                              " is invalid: valid range is a finite number");
        }
        return v.get<double>();
    };
    std::string ignored;
    for (const auto& [key, value] : j.items()) {
        bool used = false;
        for_each_scene_parameter(s, [&](const scene_parameter& p, double& field) {
            if (!(p.use & used_by_theory) || p.key != key) return;
            field = number(key, value);
            used = true;
        });
        if (key == "M0") {
            initial_mass = number(key, value);
            used = true;
        } else if (key == "closure") {
            if (!value.is_string() || (value != "walters" && value != "hagen"))
                throw usage_error("flag --scene: " + path + ": field \"closure\" = " + value.dump() +
                                  " is invalid: valid range is one of \"walters\", \"hagen\"");
            closure = value.get<std::string>();
            used = true;
        }
        if (!used) {
            if (!ignored.empty()) ignored += ", ";
            ignored += key;
        }
    }
    if (!ignored.empty())
        std::cerr << program << ": note: " << path << ": not scene keys, left aside: " << ignored << "\n";
}

/// The --closure flag shared by the subcommands that evaluate Eq. (diff).
inline void add_closure_flag(options& o, std::string& closure_name) {
    o.add("closure", closure_name, "walters|hagen",
          "tan(phi) and B from Jenike's rule and " + equation_ref("eq-B") + " (walters), or the Hagen closure "
          "tan(phi) = mu_o, B = 1/4, alpha = 1/(2 mu_o), gamma = (1 - beta)/mu_o (hagen)");
}

/// Checks --closure after parsing and returns whether it selects the Hagen closure, which
/// overrides alpha, gamma and the wall yield locus: giving those flags with it is an error,
/// not a silently ignored value.
inline bool hagen_closure_selected(const options& o, const std::string& closure_name) {
    if (closure_name != "walters" && closure_name != "hagen")
        throw usage_error("flag --closure: '" + closure_name + "' is not one of walters, hagen");
    if (closure_name == "walters") return false;
    for (const char* f : {"alpha", "gamma", "mu-wall", "tan-delta"})
        if (o.given(f))
            throw usage_error(std::string("flag --") + f +
                              " has no effect with --closure hagen (which sets tan(phi) = mu_o, B = 1/4, "
                              "alpha = 1/(2 mu_o), gamma = (1 - beta)/mu_o)");
    return true;
}

/// The one-line JSON object every subcommand writes (study/json.hpp).
using study::json_object;

/// SIGINT and SIGTERM call `handler` (which asks a long run to stop with its state saved);
/// SA_RESETHAND: a second signal kills the program at once.
inline void install_stop_signals(void (*handler)(int)) {
    struct sigaction sa {};
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

/// A subcommand: `grandis <name> [flags]`. run gets argv with argv[0] = the subcommand.
struct command {
    std::string name;
    std::string summary;
    std::function<int(int, char**)> run;
};

inline std::vector<command>& registry() {
    static std::vector<command> commands;
    return commands;
}

/// Registers a subcommand at static-initialisation time: one per apps/grandis/*.cpp.
struct registrar {
    explicit registrar(command c) { registry().push_back(std::move(c)); }
};

/// The program's exit statuses (besides 0, success, and 128 + a signal's number after
/// SIGINT or SIGTERM): `grandis --help` lists them.
enum exit_status : int {
    exit_failure = 1,   ///< a run or a model failed (the library's message on stderr)
    exit_bad_input = 2, ///< bad input: the flag, file or value named on stderr, nothing on stdout
    exit_io_error = 3,  ///< a file (or stdout) could not be written: the file named on stderr
};

/// Runs a subcommand body, turning the library's and the parser's errors into the
/// program's contract: one line on stderr, exit status 2 for bad input, 3 for a file
/// that could not be written (io_error, a failed file-system call), 1 for the rest.
template <class Body>
int guarded(const std::string& program, Body&& body) {
    try {
        return body();
    } catch (const usage_error& e) {
        std::cerr << program << ": " << e.what() << "\n";
    } catch (const invalid_parameter& e) {
        std::cerr << program << ": " << flag_for_parameter(e.parameter()) << " = " << options::format(e.value())
                  << " is invalid: valid range is " << e.valid_range() << "\n";
    } catch (const io_error& e) {
        std::cerr << program << ": " << e.what() << "\n";
        return exit_io_error;
    } catch (const std::filesystem::filesystem_error& e) {
        std::cerr << program << ": " << e.what() << "\n";
        return exit_io_error;
    } catch (const std::exception& e) {
        std::cerr << program << ": " << e.what() << "\n";
        return exit_failure;
    }
    return exit_bad_input;
}

} // namespace grandis::cli
