"""Forced discharge of the paper's reference silo for four piston masses: M(t) and Q(M)
from the theory (automatic model), with the closed-form limits Q_ini and Q_end and the
paper's exponential law fitted to each curve. docs/python.md walks through it.

    PYTHONPATH=build/release/python python3 python/examples/discharge_plot.py \
        --out /tmp/python_discharge.png

(the committed docs/figures/python_discharge.png: bash docs/figures/make_theory.sh)
"""

import argparse

import matplotlib.pyplot as plt
import numpy as np

import grandis

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="python_discharge.png", help="the PNG to write (default: %(default)s)")
parser.add_argument("--M0", type=float, default=0.5, help="initial mass of grains (kg, default: %(default)s)")
args = parser.parse_args()

fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
for piston_mass, color in zip((0.0, 2.0, 6.0, 10.0), ("k", "tab:blue", "tab:orange", "tab:red")):
    scene = grandis.Scene(piston_mass=piston_mass)  # D_s = 30 d, D_o = 6 d, d = 1 mm, glass
    r = grandis.discharge(scene, args.M0, model="automatic", grid=300)
    if r.end == "arrested":  # Eq. (diff) has no real rate at M0: the column does not move
        print(f"M_p = {piston_mass:g} kg: arrested at M0 = {args.M0:g} kg")
        continue
    print(f"M_p = {piston_mass:g} kg: {r.model}, {r.end}, T = {r.discharge_time:.0f} s")
    label = f"$M_p$ = {piston_mass:g} kg ({r.model}, T = {r.discharge_time:.0f} s)"
    ax_t.plot(r.t, r.M, color=color, label=label)

    moving = r.Q > 0
    ax_m.plot(r.M[moving], 1e3 * r.Q[moving], color=color)
    fit = grandis.fit_exponential_rate(r.M[moving], r.Q[moving])
    m = np.linspace(0, args.M0, 100)
    if fit.law is not None:  # None where the fit is not identifiable (fit.reason says why)
        ax_m.plot(m, 1e3 * fit.law(m), ":", color=color)
    ax_m.plot([args.M0], [1e3 * grandis.initial_rate(scene, args.M0).flow_rate], "o", color=color, mfc="none")
    q_end = grandis.final_rate(scene)
    if q_end.flowing:
        ax_m.plot([0], [1e3 * q_end.flow_rate], "s", color=color, mfc="none")

ax_t.set_xlabel("t (s)")
ax_t.set_ylabel("M (kg)")
ax_t.legend(fontsize=8)
ax_m.set_xlabel("M (kg)")
ax_m.set_ylabel("Q (g/s)")
ax_m.set_yscale("log")
ax_m.set_ylim(0.3, 100)
ax_m.set_title("lines: the model used; dotted: exponential fit; o: $Q_{ini}$, □: $Q_{end}$", fontsize=9)
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print(f"wrote {args.out}")
