#!/usr/bin/env python3
"""The CPU time of a `grandis study` file, from the pilot runs (docs/reports/validation_study.md, "Pilot").

Model, per (geometry, seed) and point, in grain-seconds G (grains in the silo times
simulated time), CPU seconds = G / dt / R:
  column (pour, settle):    G_col = 1088 (N / 5000) (H / H_0)          [pilot: 1088 for 5000 grains, D_s = 12 mm]
  piston settling:          G_p   = 0.08 s N                            [pilot: 200-525 for 5000 grains]
  discharge:                G_d   = 5098 (N / 5000)^2 f(P) (Q_free(6 mm) / Q_free(D_o))
(N grains leave at a rate that does not depend on D_s: G_d ~ N^2 / Q; the D_s sweep's
points at 40 kPa took 144 s and 711 s of one thread for 3100 and 7000 grains, a ratio of
4.9 against (7000 / 3100)^2 = 5.1), with H the column height (N / D_s^2), f(P) the
discharge's grain-seconds relative to the
free one (pilot: 1, 0.81, 0.65, 0.52 at 0, 10, 30, 61 kPa; extrapolated beyond),
Q_free ~ (D_o - 1.72 d)^2.5, and R = 7e6 particle-steps per CPU second (the pilots' rate
on this 2-core machine under load, one thread, nice 10). Points of one geometry and seed
share one column; a point listed in several files is counted in each file, once in the
total.
The machine hours on 2 workers assume the tasks spread evenly over them; a file of few
long chains (a column and its points run one after the other, e.g. paper_silo.study, or
fig6b_silo.study's three seeds) takes longer: run a single chain with --threads 2 and
divide its CPU hours by the two-thread speed-up (about 1.6 on this machine). The rate R is
the 3000-7000-grain one; at 3e4 grains the kernel runs at about 0.68 of it.
Usage: estimate_cost.py FILE...   (prints CPU hours per file and the machine hours on 2 workers)
"""
import math, sys

R = 7e6
F_P = [(0, 1.0), (1e3, 0.97), (1e4, 0.81), (3e4, 0.65), (6.1e4, 0.52), (1e5, 0.45), (1e9, 0.45)]


def f_of_p(p):
    if p <= 0:
        return 1.0
    for (p0, f0), (p1, f1) in zip(F_P, F_P[1:]):
        if p <= p1:
            if p0 == 0:
                return f0 + (f1 - f0) * p / p1
            return f0 + (f1 - f0) * math.log(p / p0) / math.log(p1 / p0)
    return F_P[-1][1]


def parse(path):
    defaults = {"d": 1e-3, "rho": 2500, "grains": 3000, "seeds": "1,2,3", "dt": 4.6e-6}
    geoms = []
    for line in open(path):
        tok = line.split("#")[0].split()
        if not tok:
            continue
        if tok[0] == "defaults":
            defaults.update(kv.split("=") for kv in tok[1:])
        elif tok[0] == "geometry":
            g = dict(defaults)
            g.update(kv.split("=") for kv in tok[2:])
            g["name"], g["points"] = tok[1], []
            geoms.append(g)
        elif tok[0] in ("pressures", "masses"):
            g = geoms[-1]
            As = math.pi / 4 * float(g["Ds"]) ** 2
            for v in tok[1:]:
                g["points"].append(float(v) if tok[0] == "pressures" else float(v) * 9.81 / As)
    return geoms


def cost(geoms, seen):
    cpu = 0.0
    for g in geoms:
        n, ds, do, dt = float(g["grains"]), float(g["Ds"]), float(g["Do"]), float(g["dt"])
        h_ratio = (n / 5000) * (0.012 / ds) ** 2
        q_ratio = ((6e-3 - 1.72e-3) / (do - 1.72 * float(g["d"]))) ** 2.5
        for seed in g["seeds"].split(","):
            col = (g["name"], seed)
            pts = [(g["name"], p, seed) for p in g["points"] if (g["name"], p, seed) not in seen]
            if pts and col not in seen:
                cpu += 1088 * (n / 5000) * h_ratio / dt / R
                seen.add(col)
            for key in pts:
                p = key[1]
                G = (0.08 * n if p > 0 else 0) + 5098 * (n / 5000) ** 2 * f_of_p(p) * q_ratio
                cpu += G / dt / R
                seen.add(key)
    return cpu


total_seen, total = set(), 0.0
for path in sys.argv[1:]:
    geoms = parse(path)
    alone = cost(geoms, set())
    shared = cost(geoms, total_seen)
    total += shared
    print(f"{path}: {alone / 3600:.2f} CPU h alone, {shared / 3600:.2f} CPU h after the files before it; "
          f"{alone / 7200:.2f} h on 2 workers")
print(f"all: {total / 3600:.2f} CPU h, {total / 7200:.2f} h of the 2-core machine on 2 workers")
