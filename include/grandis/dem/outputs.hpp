#pragma once
// The files of a silo run in its output folder: series.csv (the time series),
// wall_profile.csv (the side-wall pressure by height), discharged.csv (the removal log),
// and the VTK collections dem.pvd and geometry.pvd; opening them with their headers, or,
// after a restart, cutting each back to its length at the checkpoint and appending
// (silo_outputs). Every write is checked (core/files.hpp check_output: an io_error naming
// the file).

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <grandis/core/files.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/vtk_series.hpp>

namespace grandis::dem {

/// The output files of a run.
class silo_outputs {
public:
    /// bytes[k] of a run that wrote no files
    static constexpr std::uint64_t no_output = ~std::uint64_t{0};
    /// The CSV files, in the order of `bytes` and path(k).
    static constexpr const char* names[3] = {"series.csv", "wall_profile.csv", "discharged.csv"};
    /// The CSV files by index: series.csv, wall_profile.csv, discharged.csv.
    enum file : std::size_t { series_file = 0, profile_file = 1, log_file = 2 };

    /// Bytes of series.csv, wall_profile.csv, discharged.csv at the last checkpoint
    /// (no_output: no files were written).
    std::array<std::uint64_t, 3> bytes{no_output, no_output, no_output};
    std::ofstream series;  ///< series.csv
    std::ofstream profile; ///< wall_profile.csv
    std::ofstream log;     ///< discharged.csv
    pvd_collection pvd_grains; ///< dem.pvd
    pvd_collection pvd_walls;  ///< geometry.pvd

    /// The path of CSV file k in the folder the files were opened in.
    [[nodiscard]] std::string path(std::size_t k) const { return dir_ + "/" + names[k]; }
    /// The folder ("" before open()).
    [[nodiscard]] const std::string& folder() const noexcept { return dir_; }

    /// Opens the files in `dir` (created if missing). A fresh run (`append` false)
    /// writes the headers; a restart cuts each file back to its length at the checkpoint
    /// (the rows after it are written again) and appends: a file shorter than that, or
    /// missing, is a checkpoint_error naming `checkpoint`. With VTK frames (vtk), the
    /// collections keep their first `frames` entries.
    void open(const std::string& dir, bool append, const std::string& checkpoint, bool vtk, int frames) {
        dir_ = dir;
        std::filesystem::create_directories(dir_);
        if (append)
            for (std::size_t k = 0; k < 3; ++k) {
                std::error_code ec;
                const auto have = std::filesystem::file_size(path(k), ec);
                if (ec || have < bytes[k])
                    throw checkpoint_error("checkpoint " + checkpoint + ": it continues " + path(k) + " of " +
                                           std::to_string(bytes[k]) + " bytes, but that file " +
                                           (ec ? std::string("is missing") : "holds " + std::to_string(have)) +
                                           " (restart with the output folder of the run that wrote the checkpoint)");
                std::filesystem::resize_file(path(k), bytes[k]);
            }
        const auto mode = append ? std::ios::app : std::ios::trunc;
        std::ofstream* files[3] = {&series, &profile, &log};
        for (std::size_t k = 0; k < 3; ++k) {
            errno = 0;
            files[k]->open(path(k), std::ios::out | mode);
            check_output(*files[k], path(k));
        }
        if (vtk) {
            // A restart keeps the frames before the checkpoint.
            pvd_grains = pvd_collection(dir_ + "/dem.pvd");
            pvd_walls = pvd_collection(dir_ + "/geometry.pvd");
            const auto keep = static_cast<std::size_t>(frames);
            pvd_grains.resume(keep);
            pvd_walls.resume(keep);
        }
        series.precision(10);
        profile.precision(8);
        log.precision(12);
        if (!append) {
            series << "t_s,phase,grains_in_silo_count,M_kg,discharged_mass_kg,Q_kg_per_s,Q_smooth_kg_per_s,"
                      "base_force_N,base_pressure_Pa,wall_force_N,wall_pressure_mean_Pa,piston_z_m,piston_v_m_per_s,"
                      "piston_force_N,K_in_J,K_rot_J,E_el_J,E_el_t_J,U_g_J,W_g_W,W_p_W,W_out_W,W_d_W,dK_dt_W,"
                      "dE_el_dt_W,balance_residual_W,cum_W_g_J,cum_W_p_J,cum_W_out_J,cum_W_d_J\n";
            profile << "t_s,z_m,wall_pressure_Pa\n";
            log << "t_s,mass_kg,id_index\n"; // t from the start of the run, as series.csv
            for (std::size_t k = 0; k < 3; ++k) {
                errno = 0;
                files[k]->flush();
                check_output(*files[k], path(k));
            }
        }
    }

    /// Flushes every open CSV file, checked.
    void flush() {
        std::ofstream* files[3] = {&series, &profile, &log};
        for (std::size_t k = 0; k < 3; ++k)
            if (files[k]->is_open()) {
                errno = 0;
                files[k]->flush();
                check_output(*files[k], path(k));
            }
    }

    /// Before a checkpoint: flushes the files (checked) and records their lengths in
    /// `bytes` (no_output when no files are open).
    void record_lengths() {
        bytes.fill(no_output);
        if (!series.is_open()) return;
        std::ofstream* files[3] = {&series, &profile, &log};
        for (std::size_t k = 0; k < 3; ++k) {
            errno = 0;
            files[k]->flush();
            check_output(*files[k], path(k));
            bytes[k] = static_cast<std::uint64_t>(std::filesystem::file_size(path(k)));
        }
    }

private:
    std::string dir_;
};

} // namespace grandis::dem
