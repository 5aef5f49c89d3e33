#pragma once
// The silo scene and the paper's protocol (Sec. "Simulations"): insert grains without
// overlaps, settle with the orifice plugged until the kinetic energy per grain falls below
// a threshold, place the piston and settle again, remove the plug, discharge. Grains that
// leave are removed and logged; optional re-insertion at the top keeps the column height
// constant. Measurements: CSV time series (M, Q, base and wall stress, piston, the
// energy terms of Eq. (energy-balance)), wall-stress profiles, VTK snapshots, checkpoints.
//
// The entry header of the silo run; its parts:
//   silo_config.hpp  silo_config, silo_result, phase, run_observer and the other value types
//   time_step.hpp    the time-step limits and the checks of a configuration
//   fill.hpp         the lattice fill, pouring layer by layer, re-insertion
//   outputs.hpp      series.csv, wall_profile.csv, discharged.csv, the VTK collections
//   checkpoint.hpp   the scene a checkpoint records, saving and loading a run
//   protocol.hpp     silo_simulation: the protocol, its measurements and outcomes

// The standard headers this header has always brought in (code that includes it may rely on them).
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include <grandis/dem/checkpoint.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/fill.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/outputs.hpp>
#include <grandis/dem/protocol.hpp>
#include <grandis/dem/silo_config.hpp>
#include <grandis/dem/system.hpp>
#include <grandis/dem/time_step.hpp>
#include <grandis/dem/vtk_series.hpp>
