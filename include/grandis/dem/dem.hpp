#pragma once
// grandis::dem: the embedded DEM reference kernel (see docs/dem.md).
#include <grandis/dem/contact.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/dem/system.hpp>
