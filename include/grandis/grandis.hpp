#pragma once
// grandis: the closed-form theory of (forced) silo discharge. This umbrella header needs
// only Eigen and Boost headers; the dynamics (grandis/dynamics/) and the DEM kernel
// (grandis/dem/) have their own headers and CMake targets.

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/core/version.hpp>

#include <grandis/stress/janssen.hpp>
#include <grandis/stress/walters.hpp>

#include <grandis/rheology/dissipation.hpp>
#include <grandis/rheology/mu_of_i.hpp>

#include <grandis/energy/balance.hpp>
#include <grandis/energy/power_terms.hpp>
#include <grandis/energy/final_stage.hpp>

#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>
#include <grandis/flow/quasi_static.hpp>

#include <grandis/analysis/scaling_exponents.hpp>
