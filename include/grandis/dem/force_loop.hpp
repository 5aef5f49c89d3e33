#pragma once
// The force loop of the DEM kernel, templated on the contact law (contact_law.hpp): the
// pair loop over a thread's rows of the half neighbour list (pair_forces) and one wall
// contact of a grain (wall_contact), on raw pointers to the system's arrays
// (grain_pointers, pair_list_pointers). particle_system::evaluate runs them in its
// parallel region; walls.hpp finds the wall contacts.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <grandis/dem/contact_law.hpp>
#include <grandis/dem/records.hpp>

namespace grandis::dem {

/// The grain arrays a force evaluation reads and writes (particle_system's storage; the
/// arrays keep their lengths while the loops run).
struct grain_pointers {
    // positions, velocities, spins (read)
    const double* x;   ///< x (m)
    const double* y;   ///< y (m)
    const double* z;   ///< z (m)
    const double* vx;  ///< velocity x (m/s)
    const double* vy;  ///< velocity y (m/s)
    const double* vz;  ///< velocity z (m/s)
    const double* wx;  ///< angular velocity x (1/s)
    const double* wy;  ///< angular velocity y (1/s)
    const double* wz;  ///< angular velocity z (1/s)
    const double* radius;    ///< radius (m)
    const double* mass;      ///< mass (kg)
    const double* inv_mass;  ///< 1 / mass (1/kg)
    // the force and torque accumulators of the wall loop (the pair loop writes a thread's own)
    double* fx;  ///< force x (N)
    double* fy;  ///< force y (N)
    double* fz;  ///< force z (N)
    double* tx;  ///< torque x (N m)
    double* ty;  ///< torque y (N m)
    double* tz;  ///< torque z (N m)
};

/// The half neighbour list (CSR) and its shear histories, 3 per entry.
struct pair_list_pointers {
    const std::uint32_t* row_start; ///< the partners of i are nbr[row_start[i]] .. nbr[row_start[i+1]-1]
    const std::uint32_t* nbr;       ///< partner indices, each above its owner's
    double* shear;                  ///< the history xi of each entry, oriented with n from partner to owner
};

/// The pair forces of rows [lo, hi) of the list with the law Law of the constants c
/// (Law::of(c)), added to F (fx, fy, fz, tx, ty, tz of this thread). Advance: add v_t dt to each history (a step's evaluation); else evaluate
/// the stored history and leave it as it is (particle_system::refresh_forces()).
/// Check: record overlaps beyond max_overlap_fraction of r_i + r_j in acc.worst_overlap
/// (the first evaluation after a rebuild: the check costs the hot loop ~3 %, so it runs
/// every ~35 steps, not every step). Tally: book the dissipated power and the elastic
/// energies in acc (particle_system::energy_tally). Not inlined into the caller's
/// parallel region, and without GCC's straight-line (SLP) vectorization: it pairs scalar
/// operations of this latency-bound loop into vector ones, whose packing and unpacking
/// made it 6 % slower.
template <contact_law Law, bool Advance, bool Check, bool Tally>
[[gnu::noinline, gnu::optimize("no-tree-slp-vectorize")]] void pair_forces(const contact_constants& c, const grain_pointers& g, const pair_list_pointers& list,
                                   std::size_t lo, std::size_t hi, double* const F[6], double dt, double max_overlap_fraction,
                                   step_tally& acc) {
    // The law's factors computed here, not copied from memory: GCC 12 then keeps them in
    // registers, where a copy let it pair their loads into vector operations that cost
    // the loop's chain of dependent operations 7 %.
    const Law law = Law::of(c);
    double diss = 0, eel = 0, etl = 0;
    // Local restrict pointers: the force buffers alias none of the particle arrays,
    // which lets the compiler keep loads in registers across the stores.
    const double* __restrict X = g.x; const double* __restrict Yp = g.y; const double* __restrict Z = g.z;
    const double* __restrict VX = g.vx; const double* __restrict VY = g.vy; const double* __restrict VZ = g.vz;
    const double* __restrict WX = g.wx; const double* __restrict WY = g.wy; const double* __restrict WZ = g.wz;
    const double* __restrict R = g.radius; const double* __restrict IM = g.inv_mass;
    const std::uint32_t* __restrict RS = list.row_start; const std::uint32_t* __restrict NB = list.nbr;
    double* __restrict SH = list.shear;
    double* __restrict F0 = F[0]; double* __restrict F1 = F[1]; double* __restrict F2 = F[2];
    double* __restrict F3 = F[3]; double* __restrict F4 = F[4]; double* __restrict F5 = F[5];
    const double h = dt;
    const double olim = max_overlap_fraction;
    for (std::size_t i = lo; i < hi; ++i) {
        const double xi = X[i], yi = Yp[i], zi = Z[i], ri = R[i];
        for (std::uint32_t k = RS[i]; k < RS[i + 1]; ++k) {
            const std::size_t j = NB[k];
            const double dx = xi - X[j], dy = yi - Yp[j], dz = zi - Z[j];
            const double rs = ri + R[j];
            const double r2 = dx * dx + dy * dy + dz * dz;
            double* sh = &SH[3 * static_cast<std::size_t>(k)];
            if (r2 >= rs * rs) { // history dropped (written only when set: stores cost more than loads)
                if (sh[0] != 0.0 || sh[1] != 0.0 || sh[2] != 0.0) {
                    if constexpr (!Tally) {
                        sh[0] = sh[1] = sh[2] = 0.0;
                        continue;
                    }
                    // its spring energy at last step's overlap is lost with it
                    const double r = std::sqrt(r2);
                    const double vn = ((VX[i] - VX[j]) * dx + (VY[i] - VY[j]) * dy + (VZ[i] - VZ[j]) * dz) / r;
                    const double delta_old = rs - r + vn * h;
                    if (delta_old > 0.0) {
                        double meff = 0.0;
                        if constexpr (Law::separation_needs_mass) meff = 1.0 / (IM[i] + IM[j]);
                        diss += law.lost_spring_power(ri * R[j] / rs, meff, delta_old,
                                                      sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2], h);
                    }
                    sh[0] = sh[1] = sh[2] = 0.0;
                }
                continue;
            }
            const double r = std::sqrt(r2), rinv = 1.0 / r;
            const double nx = dx * rinv, ny = dy * rinv, nz = dz * rinv;
            const double delta = rs - r;
            if constexpr (Check)
                if (delta > olim * rs) acc.worst_overlap.keep_worse({delta / rs, delta, i, j, -1});
            const double reff = ri * R[j] / rs;
            const double meff = 1.0 / (IM[i] + IM[j]);
            const double vrx = VX[i] - VX[j], vry = VY[i] - VY[j], vrz = VZ[i] - VZ[j];
            const double vn = vrx * nx + vry * ny + vrz * nz;
            const double cri = ri - 0.5 * delta, crj = R[j] - 0.5 * delta;
            const double Wx = cri * WX[i] + crj * WX[j], Wy = cri * WY[i] + crj * WY[j],
                         Wz = cri * WZ[i] + crj * WZ[j];
            // v_t at the contact: v_r - vn n + n x W  (surface_model_default.h)
            const double vtx = vrx - vn * nx + (ny * Wz - nz * Wy);
            const double vty = vry - vn * ny + (nz * Wx - nx * Wz);
            const double vtz = vrz - vn * nz + (nx * Wy - ny * Wx);
            const contact_forces cf =
                law.template evaluate<Advance, Tally>(reff, meff, delta, nx, ny, nz, vn, vtx, vty, vtz, sh, h, diss);
            const double fn = cf.fn, ftx = cf.ft[0], fty = cf.ft[1], ftz = cf.ft[2];
            if constexpr (Tally) {
                eel += law.normal_energy(cf, delta);
                etl += 0.5 * cf.kt * cf.history2;
            }
            const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
            const double t1 = ny * ftz - nz * fty, t2 = nz * ftx - nx * ftz, t3 = nx * fty - ny * ftx;
            F0[i] += Fx; F1[i] += Fy; F2[i] += Fz;
            F0[j] -= Fx; F1[j] -= Fy; F2[j] -= Fz;
            F3[i] -= cri * t1; F4[i] -= cri * t2; F5[i] -= cri * t3;
            F3[j] -= crj * t1; F4[j] -= crj * t2; F5[j] -= crj * t3;
        }
    }
    acc.dissipation += diss;
    acc.elastic_normal += eel;
    acc.elastic_tangential += etl;
}

/// One wall contact of grain i (R* = r_i, m* = m_i) with unit normal n (from the wall to
/// the grain), overlap delta and wall velocity vw: the law's force and torque added to the
/// grain's accumulators (and written to out_force), the energies to acc when
/// energy_tally, an overlap beyond max_overlap_fraction of 2 r_i recorded (wall: the
/// wall_kind). hist: the contact's history, advanced when `advance`. Returns the normal
/// force along n.
template <contact_law Law>
double wall_contact(const Law& law, const grain_pointers& g, std::size_t i, int wall, const double n[3], double delta,
                    const double vw[3], double* hist, step_tally& acc, double out_force[3], bool advance, bool energy_tally,
                    double dt, double max_overlap_fraction) {
    const double ri = g.radius[i];
    if (delta > max_overlap_fraction * 2 * ri) acc.worst_overlap.keep_worse({delta / (2 * ri), delta, i, i, wall});
    const double vr[3] = {g.vx[i] - vw[0], g.vy[i] - vw[1], g.vz[i] - vw[2]};
    const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
    const double cr = ri - 0.5 * delta;
    const double W[3] = {cr * g.wx[i], cr * g.wy[i], cr * g.wz[i]};
    const double vt[3] = {vr[0] - vn * n[0] + (n[1] * W[2] - n[2] * W[1]),
                          vr[1] - vn * n[1] + (n[2] * W[0] - n[0] * W[2]),
                          vr[2] - vn * n[2] + (n[0] * W[1] - n[1] * W[0])};
    const auto evaluate = [&]<bool Advance, bool Tally>() {
        return law.template evaluate<Advance, Tally>(ri, g.mass[i], delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], hist, dt,
                                                     acc.dissipation);
    };
    const contact_forces res = energy_tally
                                   ? (advance ? evaluate.template operator()<true, true>() : evaluate.template operator()<false, true>())
                                   : (advance ? evaluate.template operator()<true, false>() : evaluate.template operator()<false, false>());
    if (energy_tally) {
        acc.elastic_normal += law.normal_energy(res, delta);
        acc.elastic_tangential += 0.5 * res.kt * res.history2;
    }
    for (int a = 0; a < 3; ++a) out_force[a] = res.fn * n[a] + res.ft[a];
    g.fx[i] += out_force[0]; g.fy[i] += out_force[1]; g.fz[i] += out_force[2];
    const double t1 = n[1] * res.ft[2] - n[2] * res.ft[1], t2 = n[2] * res.ft[0] - n[0] * res.ft[2],
                 t3 = n[0] * res.ft[1] - n[1] * res.ft[0];
    g.tx[i] -= cr * t1; g.ty[i] -= cr * t2; g.tz[i] -= cr * t3;
    return res.fn;
}

} // namespace grandis::dem
