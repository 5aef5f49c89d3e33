// `grandis plot RUN_DIR`: a quick look at one DEM run (the folder `grandis dem --out`
// wrote, or a study point's columns/ID folder) as one PNG of four panels, drawn by
// gnuplot from the run's series.csv:
//   Q(t)   the discharge rate, raw and smoothed, over the discharge;
//   Q(M)   the smoothed rate against the mass in the silo (the paper's Fig. 2 view);
//   stresses  the base pressure and the mean side-wall pressure over the whole run;
//   works  the works of Eq. (energy-balance) done since the discharge began (the
//          cumulative works less their values at the first discharging sample): gravity,
//          piston, outflow and dissipation (absent when the run had no energy tally).
// The figure is written as FILE.tmp.png and renamed over FILE once gnuplot succeeded.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <grandis/core/csv.hpp>
#include <grandis/core/files.hpp>

#include "cli.hpp"

extern char** environ;

namespace {

using namespace grandis;
namespace fs = std::filesystem;

// The columns of series.csv the panels draw (all but the works are required).
const char* const required_columns[] = {"t_s", "phase", "M_kg", "Q_kg_per_s", "Q_smooth_kg_per_s", "base_pressure_Pa",
                                        "wall_pressure_mean_Pa"};
const char* const work_columns[] = {"cum_W_g_J", "cum_W_p_J", "cum_W_out_J", "cum_W_d_J"};

// The first executable `name` on PATH, or empty.
std::string find_on_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    std::stringstream dirs(path ? path : "");
    for (std::string dir; std::getline(dirs, dir, ':');) {
        if (dir.empty()) dir = ".";
        const std::string candidate = dir + "/" + name;
        if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    return {};
}

// A string as a gnuplot string literal (single quotes, '' for a quote).
std::string quoted(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
    return q + "'";
}

// The header of series.csv: the 1-based column of every name, and the cumulative works
// at the first discharging sample (empty when the run never discharged).
struct series_header {
    std::map<std::string, int> column;
    std::map<std::string, std::string> work_at_start;
};

// Reads the header and finds the discharge's first sample; usage_error naming the file
// when it cannot be read, lacks a required column or holds no rows.
series_header read_header(const fs::path& series) {
    csv_table table;
    try {
        table = csv_read(series.string());
    } catch (const io_error& e) {
        throw cli::usage_error("run folder: " + std::string(e.what()) +
                               ": valid range is a folder written by grandis dem --out (or a study point's columns/ID)");
    }
    if (table.header.empty() || (table.header.size() == 1 && table.header[0].empty()))
        throw cli::usage_error("run folder: '" + series.string() + "' is empty: valid range is the series.csv of a grandis dem run");
    std::map<std::string, int> index;
    for (std::size_t k = 0; k < table.header.size(); ++k) index[table.header[k]] = static_cast<int>(k) + 1;
    for (const char* name : required_columns)
        if (!index.count(name))
            throw cli::usage_error("run folder: '" + series.string() + "' has no column " + name +
                                   ": valid range is the series.csv of a grandis dem run (columns t_s, phase, M_kg, ...)");
    if (table.rows.empty())
        throw cli::usage_error("run folder: '" + series.string() + "' has a header but no rows: nothing to plot");
    series_header h{index, {}};
    for (const auto& cell : table.rows) {
        const auto at = [&](const std::string& name) {
            const auto k = static_cast<std::size_t>(index.at(name) - 1);
            return k < cell.size() ? cell[k] : std::string("nan");
        };
        if (at("phase") == "discharging") {
            // a work the run did not tally (nan: --no-energy-balance) is left out
            for (const char* name : work_columns)
                if (index.count(name) && csv_number(at(name))) h.work_at_start[name] = at(name);
            break;
        }
    }
    return h;
}

// The gnuplot script of the four panels.
std::string script(const fs::path& series, const std::string& png, const series_header& header, const std::string& title) {
    const auto& col = header.column;
    auto c = [&col](const char* name) { return std::to_string(col.at(name)); };
    const std::string data = quoted(series.string());
    const std::string discharging = "(strcol(" + c("phase") + ") eq 'discharging')";
    std::ostringstream s;
    s << "set terminal pngcairo size 1400,1000 font 'sans,11'\n"
      << "set output " << quoted(png) << "\n"
      << "set datafile separator ','\n"
      << "set key top right\nset grid\n"
      << "set multiplot layout 2,2 title " << quoted(title) << "\n";
    // Q(t) over the discharge
    s << "set title 'discharge rate Q(t)'\nset xlabel 't (s)'\nset ylabel 'Q (kg/s)'\n"
      << "plot " << data << " skip 1 using " << c("t_s") << ":(" << discharging << " ? $" << c("Q_kg_per_s")
      << " : NaN) with points pt 7 ps 0.4 lc rgb '#a0a0a0' title 'Q', \\\n     " << data << " skip 1 using " << c("t_s")
      << ":(" << discharging << " ? $" << c("Q_smooth_kg_per_s") << " : NaN) with lines lw 2 lc rgb '#1f77b4' title 'Q smoothed'\n";
    // Q(M)
    s << "set title 'Q against the mass in the silo'\nset xlabel 'M (kg)'\nset ylabel 'Q (kg/s)'\n"
      << "plot " << data << " skip 1 using " << c("M_kg") << ":(" << discharging << " ? $" << c("Q_smooth_kg_per_s")
      << " : NaN) with linespoints pt 7 ps 0.5 lw 2 lc rgb '#1f77b4' title 'Q smoothed'\n";
    // stresses over the whole run
    s << "set title 'stresses'\nset xlabel 't (s)'\nset ylabel 'pressure (Pa)'\n"
      << "plot " << data << " skip 1 using " << c("t_s") << ":" << c("base_pressure_Pa")
      << " with lines lw 2 lc rgb '#d62728' title 'base pressure', \\\n     " << data << " skip 1 using " << c("t_s") << ":"
      << c("wall_pressure_mean_Pa") << " with lines lw 2 lc rgb '#2ca02c' title 'mean side-wall pressure'\n";
    // cumulative works over the discharge
    const bool works = !header.work_at_start.empty();
    s << "set title 'works since the discharge began, Eq. (energy-balance)'\nset key top left\n"
      << "set xlabel 't (s)'\nset ylabel 'work (J)'\n";
    if (works) {
        const char* labels[] = {"gravity W_{g}", "piston W_{p}", "outflow W_{out}", "dissipation W_{d}"};
        const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
        s << "plot ";
        bool first = true;
        for (int k = 0; k < 4; ++k) {
            if (!header.work_at_start.count(work_columns[k])) continue;
            if (!first) s << ", \\\n     ";
            first = false;
            s << data << " skip 1 using " << c("t_s") << ":(" << discharging << " ? $" << c(work_columns[k]) << " - ("
              << header.work_at_start.at(work_columns[k]) << ") : NaN) with lines lw 2 lc rgb '" << colours[k] << "' title '" << labels[k] << "'";
        }
        s << "\n";
    } else {
        s << "unset xtics\nunset ytics\nset label 1 'no works tallied over a discharge in this run' at graph 0.5,0.5 center\n"
          << "plot NaN notitle\n";
        // (also where the run never reached its discharge)
    }
    s << "unset multiplot\n";
    return s.str();
}

int run_plot(int argc, char** argv) {
    return cli::guarded("grandis plot", [&]() -> int {
        std::string run, out;
        cli::options o("grandis plot",
                       "A quick-look PNG of one DEM run: Q(t), Q(M), the base and side-wall pressures and the cumulative\n"
                       "works, drawn by gnuplot from RUN_DIR/series.csv. Usage: grandis plot RUN_DIR [--out FILE.png]");
        o.add("run", run, "DIR", "the run's folder (grandis dem --out DIR), also given as the first argument");
        o.add("out", out, "FILE", "the PNG to write (default RUN_DIR/quicklook.png)");
        // RUN_DIR may come first, as a word without dashes
        std::vector<char*> args(argv, argv + argc);
        if (argc > 1 && argv[1][0] != '-') {
            run = argv[1];
            args.erase(args.begin() + 1);
        }
        if (!o.parse(static_cast<int>(args.size()), args.data())) return 0;
        if (run.empty()) throw cli::usage_error("no run folder given: usage is grandis plot RUN_DIR [--out FILE.png]");
        if (!fs::is_directory(run))
            throw cli::usage_error("run folder: '" + run + "' is not a folder: valid range is a folder written by grandis dem --out");
        const fs::path series = fs::path(run) / "series.csv";
        const auto columns = read_header(series);
        if (out.empty()) out = (fs::path(run) / "quicklook.png").string();
        if (fs::is_directory(out)) throw cli::usage_error("flag --out: '" + out + "' is a folder: valid range is a file name");
        const std::string gnuplot = find_on_path("gnuplot");
        if (gnuplot.empty())
            throw std::runtime_error("gnuplot not found on PATH: the figure needs it (Debian: apt-get install gnuplot-nox)");

        // The script and the figure under temporary names; the figure renamed once complete.
        const std::string tmp_png = out + ".tmp.png", gp = out + ".gp.tmp";
        std::string title = fs::path(run).filename().string();
        if (title.empty() || title == ".") title = fs::absolute(run).parent_path().filename().string();
        {
            atomic_output f(gp);
            f << script(series, tmp_png, columns, "grandis dem run " + title);
            f.commit();
        }
        std::vector<std::string> words = {gnuplot, gp};
        std::vector<char*> cargs;
        for (auto& w : words) cargs.push_back(w.data());
        cargs.push_back(nullptr);
        pid_t pid = 0;
        const int spawned = ::posix_spawn(&pid, gnuplot.c_str(), nullptr, nullptr, cargs.data(), environ);
        int status = 0;
        const bool ran = spawned == 0 && ::waitpid(pid, &status, 0) == pid;
        std::remove(gp.c_str());
        if (!ran || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            std::remove(tmp_png.c_str());
            throw std::runtime_error("gnuplot failed on " + series.string() + (ran && WIFEXITED(status) ?
                                     " (exit status " + std::to_string(WEXITSTATUS(status)) + ")" : std::string()));
        }
        std::error_code ec;
        if (fs::file_size(tmp_png, ec) == 0 || ec) {
            std::remove(tmp_png.c_str());
            throw io_error("cannot write " + out + ": gnuplot wrote no figure", out);
        }
        if (std::rename(tmp_png.c_str(), out.c_str()) != 0) {
            const int err = errno;
            std::remove(tmp_png.c_str());
            throw io_error("cannot write " + out + ": " + io_reason(err), out);
        }
        std::cout << out << "\n";
        return 0;
    });
}

cli::registrar reg{{"plot", "a quick-look PNG of a DEM run: Q(t), Q(M), pressures, works", &run_plot}};

}  // namespace
