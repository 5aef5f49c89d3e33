#pragma once
/// \file
/// Uniform random numbers with a formula of grandis' own, so that a seed gives the same
/// numbers with every standard library.
///
/// `std::mt19937_64` is specified bit for bit by the C++ standard, but
/// `std::uniform_real_distribution` is not: libstdc++, libc++ and MSVC turn the engine's
/// bits into doubles differently, so a seed would insert other grains with another
/// standard library. `uniform_real` maps one 64-bit draw to [a, b) by a fixed formula,
/// the one libstdc++ (GCC 12) uses for this engine, so that every trajectory computed
/// before this function existed stays bit-identical:
///
///     u = double(bits) * 2^-64   (round to nearest; u = 1 is replaced by the largest double below 1)
///     x = u (b - a) + a

#include <cmath>
#include <cstdint>
#include <random>

namespace grandis {

/// The engine every seeded part of grandis draws from (fully specified by the standard).
using random_engine = std::mt19937_64;

/// A number in [0, 1) from one draw of `engine`: its 64 bits rounded to the nearest double
/// and scaled by 2^-64; the one draw that rounds to 1 becomes the largest double below 1.
/// `Engine` is any engine of 64-bit draws over the whole range (random_engine, or a test's).
template <class Engine>
double uniform_unit(Engine& engine) {
    static_assert(Engine::min() == 0 && Engine::max() == UINT64_MAX, "uniform_unit needs 64 random bits per draw");
    const double u = static_cast<double>(engine()) * 0x1p-64;
    return u < 1.0 ? u : std::nextafter(1.0, 0.0);
}

/// A number in [a, b) (a < b) from one draw of `engine`: `uniform_unit(engine) * (b - a) + a`.
template <class Engine>
double uniform_real(Engine& engine, double a, double b) {
    return uniform_unit(engine) * (b - a) + a;
}

} // namespace grandis
