#pragma once
// grandis::dem: the embedded DEM reference kernel (see docs/dem.md).
#include <grandis/dem/contact.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/dem/system.hpp>

/// \namespace grandis::dem
/// The embedded DEM kernel (LIGGGHTS' hertz/tangential-history law), the silo scene and
/// protocol (docs/dem.md), its files (CSV, VTK, checkpoints) and the LIGGGHTS deck
/// (docs/dem_runs.md).
