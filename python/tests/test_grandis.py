"""The grandis Python module against the C++ library, through the grandis program.

The module and the program are built from the same headers; these tests check that the
binding passes every argument through and gives back the same numbers: `grandis predict
--json` and `grandis discharge --json/--csv` (GRANDIS_CLI), `grandis dem --json --out`,
on seeded random scenes. Ranges of the random scenes (SI units):
  D_s in [0.02, 0.2] m, d in [0.5, 2] mm, D_o in [4 d, 0.5 D_s], rho in [1000, 8000] kg/m^3,
  phi in [0.5, 0.64], M_p in [0, 50] kg (a quarter of the scenes free, M_p = 0),
  M0 in [0.05, 5] kg, mu_wall in [0.1, 0.9], tan_delta in [0.1, 0.4], beta in [0.5, 0.9],
  mu_o in [0.1, 0.3], k in [1, 2], g in [1, 20] m/s^2.
Run: PYTHONPATH=build/release/python GRANDIS_CLI=build/release/bin/grandis \
     python3 -m unittest discover -s python/tests -v
"""

import ast
import contextlib
import copy
import inspect
import io
import json
import math
import multiprocessing
import os
import pickle
import random
import re
import subprocess
import sys
import tempfile
import tokenize
import unittest

import numpy as np

import grandis

CLI = os.environ.get("GRANDIS_CLI", "grandis")
EXAMPLES = os.environ.get("GRANDIS_EXAMPLES",
                          os.path.join(os.path.dirname(__file__), "..", "examples"))

# Scene keyword -> flag of `grandis predict` / `grandis discharge`.
# The program's flag of each theory parameter, from the one table (core/scene_parameters.hpp).
FLAGS = {p["name"]: p["flag"] for p in grandis.scene_parameters() if p["theory"]}


def relative(a, b):
    """|a - b| / max(|a|, |b|), 0 when both are 0."""
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale


def random_scene(rng):
    """A scene drawn from the ranges in the module docstring, and its initial mass."""
    ds = rng.uniform(0.02, 0.2)
    d = rng.uniform(0.5e-3, 2e-3)
    kw = dict(
        silo_diameter=ds, grain_diameter=d, orifice_diameter=rng.uniform(4 * d, 0.5 * ds),
        material_density=rng.uniform(1000, 8000), packing_fraction=rng.uniform(0.5, 0.64),
        piston_mass=0.0 if rng.random() < 0.25 else rng.uniform(0, 50),
        wall_friction=rng.uniform(0.1, 0.9), tan_delta=rng.uniform(0.1, 0.4),
        beta=rng.uniform(0.5, 0.9), mu_o=rng.uniform(0.1, 0.3), k=rng.uniform(1, 2),
        gravity=rng.uniform(1, 20),
    )
    return kw, rng.uniform(0.05, 5)


def cli_flags(kw):
    return [x for key, value in kw.items() for x in (FLAGS[key], repr(float(value)))]


def cli_json(*args):
    out = subprocess.run([CLI, *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def read_csv(path):
    """Columns of a CSV file by name (comment lines before the header are skipped)."""
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    names = lines[0].strip().split(",")
    rows = [line.strip().split(",") for line in lines[1:] if line.strip()]
    columns = {}
    for j, name in enumerate(names):
        cells = [r[j] for r in rows]
        try:
            columns[name] = np.array([float(c) for c in cells])
        except ValueError:
            columns[name] = np.array(cells)
    return columns


def column(columns, quantity):
    """The column of a quantity with or without its unit in the name (t, t_s; M, M_kg)."""
    for suffix in ("", "_s", "_kg", "_kg_s", "_kg/s", "_kg_per_s"):
        if quantity + suffix in columns:
            return columns[quantity + suffix]
    raise KeyError(quantity)


class ClosedForms(unittest.TestCase):
    """Every closed form of `grandis predict --json` on 12 seeded random scenes."""

    def test_predict_matches_the_program(self):
        rng = random.Random(20251)
        for _ in range(12):
            kw, m0 = random_scene(rng)
            s = grandis.Scene(**kw)
            ref = cli_json("predict", *cli_flags(kw), "--M0", repr(m0))
            z0 = s.column_height(m0)
            w = grandis.walters(s)
            mine = {
                "rho_b": s.bulk_density, "De": s.effective_orifice_diameter,
                "P": s.piston_pressure, "column_height": z0, "B": w.B, "tan_phi": w.tan_phi,
                "sigma_zz_base": float(w.base_sigma_zz(z0)),
                "sigma_rr_mean": float(w.mean_sigma_rr(z0)),
                "Q_beverloo": grandis.beverloo_rate(s), "Q_hagen": grandis.hagen_rate(s),
                "Q_ini": grandis.initial_rate(s, m0).flow_rate,
                "Q_ini_hagen_closure": grandis.initial_rate(s, m0, closure="hagen").flow_rate,
                "Q_quasi_static": grandis.quasi_static_rate(s, m0).flow_rate,
                "Q_end": grandis.final_rate(s).flow_rate,
                "Q_end_reduced": grandis.final_rate_reduced(s),
                "Q_end_empirical": grandis.final_rate_empirical(s).flow_rate,
            }
            for key, value in mine.items():
                with self.subTest(scene=kw, key=key):
                    self.assertLessEqual(relative(value, ref[key]), 1e-13, (value, ref[key]))
            with self.subTest(scene=kw):
                self.assertEqual(grandis.initial_rate(s, m0).flowing, ref["Q_ini_flowing"])
                self.assertEqual(grandis.quasi_static_rate(s, m0).flowing, ref["Q_quasi_static_flowing"])
                self.assertEqual(grandis.final_rate(s).flowing, ref["Q_end_flowing"])
                self.assertEqual(grandis.final_rate_empirical(s).within_validity, ref["Q_end_empirical_valid"])
                q = grandis.quasi_static_rates(s, np.array([m0, m0]))
                self.assertEqual(q.shape, (2,))
                self.assertEqual(q[0], grandis.quasi_static_rate(s, m0).flow_rate)

    def test_walters_limits_and_closures(self):
        """sigma_zz at the piston is beta P, Eq. (eq-asint-0); Q_ini under the Hagen closure
        is Hagen's rate at every mass (the paper, after Eq. eq-q-asint-inf); Closure.hagen
        and closure='hagen' are the same closure."""
        rng = random.Random(7)
        for _ in range(8):
            kw, m0 = random_scene(rng)
            s = grandis.Scene(**kw)
            w = grandis.walters(s)
            self.assertLessEqual(relative(float(w.sigma_zz(0.0)), s.beta * s.piston_pressure), 1e-15)
            z = s.column_height(m0)
            self.assertLessEqual(relative(float(w.sigma_rr(z)), w.stress_ratio * float(w.sigma_zz(z))), 1e-15)
            for m in (0.0, m0, 10 * m0):
                q = grandis.initial_rate(s, m, closure="hagen").flow_rate
                self.assertLessEqual(relative(q, grandis.hagen_rate(s)), 1e-12)
            c = grandis.Closure.hagen(s.mu_o, s.beta)
            self.assertEqual(grandis.final_rate(s, closure=c).flow_rate,
                             grandis.final_rate(s, closure="hagen").flow_rate)

    def test_peng_is_the_free_rate_at_zero_pressure_and_broadcasts(self):
        p = np.linspace(0, 1e5, 11)
        q = grandis.peng_linear_rate(3e-3, 2e-8, p)
        self.assertEqual(q.shape, p.shape)
        self.assertEqual(q[0], 3e-3)
        # linear in P: equal steps
        self.assertLessEqual(np.max(np.abs(np.diff(q, 2))), 1e-15)


class Discharge(unittest.TestCase):
    """`discharge` against `grandis discharge` on 10 seeded random scenes, every model."""

    def test_summary_matches_the_program(self):
        rng = random.Random(4242)
        cases = [("auto", "cvode-bdf", "walters"), ("quasi-static", "cvode-bdf", "walters"),
                 ("orifice-plate", "quadrature", "walters"), ("inertial", "cvode-adams", "walters"),
                 ("quasi-static", "dopri5", "walters"), ("auto", "auto", "walters"),
                 ("quasi-static", "cvode-bdf", "hagen"), ("inertial", "cvode-bdf", "hagen"),
                 ("inertial", "auto", "walters"), ("quasi-static", "auto", "hagen")]
        for model, solver, closure in cases:
            kw, m0 = random_scene(rng)
            if closure == "hagen":  # the program refuses flags the Hagen closure overrides
                del kw["wall_friction"], kw["tan_delta"]
            s = grandis.Scene(**kw)
            ref = cli_json("discharge", *cli_flags(kw), "--M0", repr(m0), "--model", model,
                           "--solver", solver, "--rtol", "1e-8", "--closure", closure)
            r = grandis.discharge(s, m0, model=model, solver=solver, rtol=1e-8, grid=[], closure=closure)
            with self.subTest(scene=kw, model=model, solver=solver, closure=closure):
                self.assertEqual(r.model, ref["model"])
                self.assertEqual(r.solver, ref["solver"])
                self.assertEqual(r.end, ref["outcome"])
                self.assertEqual(r.outcome, r.end)
                for mine, key in ((r.discharge_time, "discharge_time"), (r.mass_left, "mass_left"),
                                  (r.flow_rate_start, "Q_start"), (r.flow_rate_end, "Q_end")):
                    self.assertLessEqual(relative(mine, ref[key]), 1e-12, (key, mine, ref[key]))
                self.assertEqual(r.steps, ref["steps"])
                self.assertEqual(len(r.t), 0)

    def test_curve_matches_the_program_and_is_consistent(self):
        """M(t) and Q(t) on 401 points: equal to `grandis discharge --csv` (its 12 digits),
        M(0) = M0, M non-increasing, M(T) = mass_left, Q = -dM/dt by central differences
        within 1e-3 of max Q, and the integral of Q dt from the second point to the last one
        before the end equals the mass lost in between within 1e-4."""
        rng = random.Random(99)
        for model in ("quasi-static", "orifice-plate", "auto"):
            # the first scene of the sequence that flows at M0 (arrest: test_arrest_is_an_outcome)
            while True:
                kw, m0 = random_scene(rng)
                s = grandis.Scene(**kw)
                if grandis.quasi_static_rate(s, m0).flowing:
                    break
            r = grandis.discharge(s, m0, model=model, grid=401)
            with tempfile.TemporaryDirectory() as tmp:
                path = os.path.join(tmp, "d.csv")
                subprocess.run([CLI, "discharge", *cli_flags(kw), "--M0", repr(m0), "--model", model,
                                "--points", "401", "--csv", path], check=True, capture_output=True)
                ref = read_csv(path)
            with self.subTest(scene=kw, model=model):
                t, M, Q = r.t, r.M, r.Q
                self.assertEqual(len(t), 401)
                self.assertEqual(len(M), 401)
                self.assertEqual(len(Q), 401)
                for mine, quantity in ((t, "t"), (M, "M"), (Q, "Q")):
                    theirs = column(ref, quantity)
                    self.assertLessEqual(np.max(np.abs(mine - theirs)) / np.max(np.abs(theirs)), 1e-10, quantity)
                self.assertEqual(M[0], m0)
                self.assertTrue(np.all(np.diff(M) <= 0))
                # the grid ends at the first solve's T; the reported solve's own T differs by ~rtol
                self.assertLessEqual(abs(M[-1] - r.mass_left), 1e-7 * m0)
                if r.end == "emptied":
                    self.assertEqual(r.mass_left, 0.0)
                # central differences inside the discharge: not across its end, nor across
                # the inertial model's start-up from rest (shorter than one grid step here)
                inside = np.arange(2, len(t) - 2)
                dMdt = (M[inside + 1] - M[inside - 1]) / (t[inside + 1] - t[inside - 1])
                self.assertLessEqual(np.max(np.abs(-dMdt - Q[inside])) / np.max(Q), 1e-3)
                # mass balance between the same points (Q jumps to 0 at the end)
                integral = np.trapz(Q[1:-1], t[1:-1])
                self.assertLessEqual(relative(integral, M[1] - M[-2]), 1e-4)

    def test_arrest_is_an_outcome(self):
        """A tall wide column with a weak piston and a small orifice: Eq. (diff) has H <= 0
        at M0; the result says arrested, with the mass left."""
        s = grandis.Scene(silo_diameter=0.3, orifice_diameter=0.004, piston_mass=0.0, mu_o=0.3,
                          alpha=5.0)
        q = grandis.quasi_static_rate(s, 5.0)
        self.assertFalse(q.flowing)
        self.assertTrue(q.arrested)
        self.assertEqual(q.flow_rate, 0.0)
        r = grandis.discharge(s, 5.0, model="quasi-static", grid=5)
        self.assertEqual(r.end, "arrested")
        self.assertEqual(r.mass_left, 5.0)
        self.assertTrue(np.all(r.M == 5.0))


class Balances(unittest.TestCase):
    """`discharge_balance`: the balance's variants integrated in time."""

    def test_paper_variant_is_the_models_and_variants_differ_as_their_terms_say(self):
        """variant 'paper' gives discharge()'s quasi-static and inertial times on seeded random
        scenes; the flat base (an extra loss) takes longer and ends at its own Q(0); a
        granular temperature of 0 is the paper's balance; solvers agree within 20 rtol."""
        rng = random.Random(31)
        checked = 0
        while checked < 6:
            kw, m0 = random_scene(rng)
            s = grandis.Scene(**kw)
            if not grandis.quasi_static_rate(s, m0).flowing:
                continue
            qs = grandis.discharge(s, m0, model="quasi-static", solver="quadrature", grid=[])
            if qs.end != "emptied":
                continue
            checked += 1
            with self.subTest(scene=kw):
                paper = grandis.discharge_balance(s, m0, solver="quadrature", grid=[])
                self.assertEqual(paper.end, "emptied")
                self.assertLessEqual(relative(paper.discharge_time, qs.discharge_time), 1e-9)
                inertial = grandis.discharge_balance(s, m0, inertial=True, solver="dopri5", grid=[])
                ref = grandis.discharge(s, m0, model="inertial", solver="dopri5", grid=[])
                self.assertEqual(inertial.end, ref.end)
                self.assertLessEqual(relative(inertial.discharge_time, ref.discharge_time), 1e-7)
                zero = grandis.discharge_balance(s, m0, variant="granular-temperature", parameter=0.0,
                                                 solver="quadrature", grid=[])
                self.assertLessEqual(relative(zero.discharge_time, paper.discharge_time), 1e-9)
                flat = grandis.discharge_balance(s, m0, variant="flat-base", solver="quadrature", grid=[])
                by_ode = grandis.discharge_balance(s, m0, variant="flat-base", solver="dopri5", grid=[])
                if flat.end == "emptied":
                    self.assertGreater(flat.discharge_time, paper.discharge_time)
                    self.assertLessEqual(flat.flow_rate_end, paper.flow_rate_end)
                self.assertEqual(by_ode.end, flat.end)
                self.assertLessEqual(relative(by_ode.discharge_time, flat.discharge_time), 20e-8)
        r = grandis.discharge_balance(grandis.Scene(), 0.1, variant="flat-base", grid=50)
        self.assertEqual(len(r.t), 50)
        self.assertEqual(r.M[0], 0.1)
        self.assertTrue(np.all(np.diff(r.M) <= 0))

    def test_bad_variants_are_named(self):
        s = grandis.Scene()
        with self.assertRaises(ValueError):
            grandis.discharge_balance(s, 0.1, variant="nope")
        with self.assertRaises(ValueError):
            grandis.discharge_balance(s, 0.1, variant="paper", parameter=1.0)
        with self.assertRaises(ValueError):
            grandis.discharge_balance(s, 0.1, variant="plug-flow", transition_height=0.01)
        with self.assertRaises(grandis.InvalidParameter) as e:
            grandis.discharge_balance(s, 0.1, variant="plug-flow", parameter=2.0)
        self.assertIn("speed_ratio", str(e.exception))
        with self.assertRaises(grandis.InvalidParameter) as e:
            grandis.discharge_balance(s, -1.0)
        self.assertIn("initial_mass", str(e.exception))
        with self.assertRaises(ValueError):
            grandis.discharge_balance(s, 0.1, inertial=True, solver="quadrature")
        with self.assertRaises(grandis.InvalidParameter) as e:  # less than one grain, as discharge()
            grandis.discharge_balance(s, 1e-200)
        self.assertIn("initial_mass", str(e.exception))


class Errors(unittest.TestCase):
    """Bad input: grandis.InvalidParameter, a ValueError naming the field; as the program."""

    def check(self, parameter, call, *args, **kw):
        with self.assertRaises(ValueError) as cm:
            call(*args, **kw)
        self.assertIsInstance(cm.exception, grandis.InvalidParameter)
        self.assertEqual(cm.exception.parameter, parameter)
        self.assertIn(parameter, str(cm.exception))
        self.assertIn("valid", str(cm.exception))
        return cm.exception

    def test_scene_fields(self):
        bad = {"silo_diameter": -1.0, "orifice_diameter": 0.5, "grain_diameter": 0.0,
               "material_density": float("nan"), "packing_fraction": 0.8, "poisson_ratio": 0.5,
               "restitution": 0.0, "piston_mass": -1.0, "gravity": float("inf"), "k": -1.0,
               "tan_delta": 0.0, "outlet_density_ratio": 1.5, "friction": -0.1}
        for key, value in bad.items():
            with self.subTest(key=key):
                e = self.check(key, grandis.Scene, **{key: value})
                if not math.isnan(value):
                    self.assertEqual(e.value, value)
                # the program rejects the same value, exit status 2, nothing on stdout
                if key in FLAGS:
                    out = subprocess.run([CLI, "predict", FLAGS[key], repr(value)], capture_output=True, text=True)
                    self.assertEqual(out.returncode, 2)
                    self.assertEqual(out.stdout, "")
        self.check("piston_mass", grandis.Scene().replace, piston_mass=-2.0)

    def test_other_arguments(self):
        s = grandis.Scene()
        self.check("initial_mass", grandis.discharge, s, -1.0)
        self.check("rtol", grandis.discharge, s, 0.5, rtol=1.0)
        self.check("t_max", grandis.discharge, s, 0.5, t_max=-1.0)
        self.check("model", grandis.discharge, s, 0.5, model="fast")
        self.check("solver", grandis.discharge, s, 0.5, solver="euler")
        self.check("grid", grandis.discharge, s, 0.5, grid=1)
        self.check("closure", grandis.final_rate, s, closure="jenike")
        self.check("mass", grandis.initial_rate, s, -1.0)
        self.check("mass", s.column_height, -1.0)
        self.check("grains", grandis.SiloConfig, grains=0)
        self.check("polydispersity", grandis.SiloConfig(polydispersity=0.6).run)
        self.check("grain_diameter", grandis.SiloConfig, grain_diameter=-1.0)
        self.check("rate.size()", grandis.fit_exponential_rate, [1.0, 2.0], [1.0])
        with self.assertRaises(TypeError):
            grandis.Scene(silo_diametre=0.1)
        with self.assertRaises(TypeError):
            grandis.Scene(silo_diameter="wide")
        with self.assertRaises(AttributeError):
            s.silo_diameter = 1.0

    def check_type(self, name, call, *args, **kw):
        """A TypeError naming the argument."""
        with self.assertRaises(TypeError) as cm:
            call(*args, **kw)
        self.assertIn(name, str(cm.exception))
        self.assertNotIn("Unable to cast", str(cm.exception))

    def test_argument_types(self):
        s = grandis.Scene()
        # grid: a number of points (an int, a NumPy integer) or a 1-D sequence of times
        self.assertEqual(len(grandis.discharge(s, 0.5, grid=np.int64(5)).t), 5)
        self.assertEqual(len(grandis.discharge(s, 0.5, grid=np.array([0.0, 1.0, 2.0])).t), 3)
        self.check_type("grid", grandis.discharge, s, 0.5, grid=5.0)
        self.check_type("grid", grandis.discharge, s, 0.5, grid=True)
        self.check_type("grid", grandis.discharge, s, 0.5, grid="abc")
        self.check_type("grid", grandis.discharge, s, 0.5, grid=["a", "b"])
        e = self.check("grid", grandis.discharge, s, 0.5, grid=[[0.0, 1.0], [2.0, 3.0]])
        self.assertEqual(e.value, 2)
        self.check("grid", grandis.discharge, s, 0.5, grid=np.int64(1))
        self.check("grid", grandis.discharge, s, 0.5, grid=[1.0, 0.5])  # not ascending
        # a bool is no mass, nor a rate: TypeError; an int beyond the double range: InvalidParameter
        self.check_type("initial_mass", grandis.discharge, s, True)
        self.check_type("initial_mass", grandis.discharge, s, np.bool_(True))
        self.check_type("rtol", grandis.discharge, s, 0.5, rtol=False)
        self.check_type("mass", grandis.initial_rate, s, True)
        self.check_type("mass", s.column_height, "1")
        self.check_type("tan_phi", grandis.Closure, tan_phi=True, B=0.25, mu_o=0.2, alpha=2.5, beta=0.7, gamma=1.5)
        self.check_type("piston_mass", grandis.Scene, piston_mass=True)
        e = self.check("piston_mass", grandis.Scene, piston_mass=10**400)
        self.assertEqual(e.value, 10**400)
        self.assertLess(len(str(e)), 300)
        self.assertEqual(grandis.Scene(piston_mass=np.float32(2)).piston_mass, 2.0)
        self.assertEqual(grandis.Scene(piston_mass=3).piston_mass, 3.0)
        # counts: a Python or NumPy integer; a float, even 5.0, is a TypeError (as NumPy's)
        self.assertEqual(grandis.SiloConfig(grains=np.int64(50)).grains, 50)
        self.check_type("grains", grandis.SiloConfig, grains=50.0)
        self.check_type("threads", grandis.SiloConfig, threads=True)
        self.check("grains", grandis.SiloConfig, grains=10**30)
        # seeds: grandis dem --seed's range, [0, 2^64 - 1]
        self.assertEqual(grandis.SiloConfig(seed=2**64 - 1).seed, 2**64 - 1)
        self.assertEqual(grandis.SiloConfig(seed=np.uint64(2**63)).seed, 2**63)
        self.check("seed", grandis.SiloConfig, seed=2**64)
        self.check("seed", grandis.SiloConfig, seed=-1)
        self.check_type("seed", grandis.SiloConfig, seed=1.0)

    def test_values_the_closed_forms_refused_to_see(self):
        s = grandis.Scene()
        e = self.check("mass", grandis.initial_rate, s, float("inf"))
        self.assertIn("finite", e.valid_range)
        self.check("mass", grandis.initial_rate, s, float("nan"))
        self.check("mass", grandis.quasi_static_rate, s, float("inf"))
        self.check("free_rate", grandis.peng_linear_rate, float("nan"), 2e-8, 1e4)
        self.check("free_rate", grandis.peng_linear_rate, -1e-3, 2e-8, 1e4)
        self.check("pressure", grandis.peng_linear_rate, 3e-3, 2e-8, -1.0)
        self.check("pressure", grandis.peng_linear_rate, 3e-3, 2e-8, np.array([0.0, float("nan")]))
        self.check("pressure_coefficient", grandis.peng_linear_rate, 3e-3, float("inf"), 1.0)
        self.check("pressure", grandis.peng_linear_rate, 3e-3, 1e300, 1e300)
        self.assertLess(grandis.peng_linear_rate(3e-3, -1e-8, 1e4), 3e-3)  # a fitted slope may be negative

    def test_out_dir_that_cannot_be_written_is_named(self):
        with tempfile.TemporaryDirectory() as tmp:
            a_file = os.path.join(tmp, "file")
            open(a_file, "w").close()
            self.check("out_dir", grandis.SiloConfig, out_dir=a_file)
            self.check("out_dir", grandis.SiloConfig(grains=20, out_dir=os.path.join(a_file, "x")).run)
        self.check("out_dir", grandis.SiloConfig(grains=20, out_dir="/proc/grandis-x").run)
        self.check_type("out_dir", grandis.SiloConfig, out_dir=3)

    def test_solver_limits_are_value_errors(self):
        # the inertial model is second order: no quadrature
        with self.assertRaises(ValueError):
            grandis.discharge(grandis.Scene(), 0.5, model="inertial", solver="quadrature")


class Dem(unittest.TestCase):
    """A 100-grain silo, 0.3 s of discharge (about 2 s): the module's run is the program's."""

    KW = dict(grains=100, t_max=0.3, seed=3)

    def test_energy_balance_off_is_the_same_run_with_nan_energies(self):
        on = grandis.SiloConfig(**self.KW).run()
        cfg = grandis.SiloConfig(energy_balance=False, **self.KW)
        self.assertFalse(cfg.energy_balance)
        off = cfg.run()
        for name in ("E_el_J", "E_el_t_J", "W_d_W", "dE_el_dt_W", "balance_residual_W", "cum_W_d_J"):
            self.assertTrue(np.all(np.isnan(off.series[name])), name)
            self.assertTrue(np.all(np.isfinite(on.series[name])), name)
        self.assertGreater(np.count_nonzero(on.series["W_d_W"]), 10)
        for name in ("t_s", "M_kg", "discharged_mass_kg", "K_in_J", "W_g_W", "base_pressure_Pa"):
            self.assertTrue(np.array_equal(on.series[name], off.series[name]), name)
        with self.assertRaises(TypeError):
            grandis.SiloConfig(energy_balance=1)

    def test_tiny_run_matches_the_program(self):
        cfg = grandis.SiloConfig(**self.KW)
        self.assertEqual(cfg.grains, 100)
        r = cfg.run()
        t, M, Q = r.t, r.M, r.Q
        n = len(t)
        self.assertGreater(n, 10)
        for name, a in r.series.items():
            self.assertEqual(len(a), n, name)
        self.assertTrue(np.all(np.diff(t) > 0))
        self.assertEqual(len(M), n)
        self.assertEqual(len(Q), n)
        discharging = r.series["phase"] == "discharging"
        self.assertGreater(np.count_nonzero(discharging), 10)
        self.assertTrue(np.all(np.diff(M[discharging]) <= 0))   # grains only leave (no re-insertion)
        self.assertTrue(np.all(Q >= 0))
        # the mass discharged is the mass the silo lost while discharging, and the last row's
        self.assertLessEqual(relative(r.discharged_mass, r.series["discharged_mass_kg"][-1]), 1e-9)
        self.assertEqual(r.outcome, "t_max")
        self.assertEqual(r.grains, 100)
        with tempfile.TemporaryDirectory() as tmp:
            ref = cli_json("dem", "--grains", "100", "--t-max", "0.3", "--seed", "3", "--out", tmp)
            series = read_csv(os.path.join(tmp, "series.csv"))
        for key in ("fill_height", "base_pressure_static", "Q_mean", "discharge_time", "discharged_mass", "dt"):
            self.assertLessEqual(relative(getattr(r, key), ref[key]), 1e-12, key)
        self.assertLessEqual(relative(r.t_unplug, ref["t_unplug_s"]), 1e-12)
        # a 100-grain column is too short for a bulk value: None here, null in the JSON
        for key in ("bulk_density", "packing_fraction"):
            if ref[key] is None:
                self.assertIsNone(getattr(r, key), key)
                self.assertFalse(r.bulk_density_measured)
                self.assertTrue(r.bulk_density_note)
            else:
                self.assertLessEqual(relative(getattr(r, key), ref[key]), 1e-12, key)
        self.assertEqual(r.discharged_grains, ref["discharged_grains"])
        self.assertEqual(r.remaining_grains, ref["remaining_grains"])
        for quantity, mine in (("t", t), ("M", M), ("Q", Q)):
            theirs = column(series, quantity)
            self.assertEqual(len(theirs), n)
            self.assertLessEqual(np.max(np.abs(mine - theirs)) / np.max(np.abs(theirs)), 1e-9, quantity)


    def test_hooke_law_and_the_piston_end_are_the_programs(self):
        """contact_law='hooke' (LIGGGHTS' hooke/history, spring from characteristic_velocity)
        and piston_end_height run the same discharge as the program's flags; a law not in
        the library is refused naming contact_law."""
        kw = dict(self.KW, contact_law="hooke", characteristic_velocity=0.5, piston_mass=0.05, piston_end_height=0.002)
        cfg = grandis.SiloConfig(**kw)
        self.assertEqual(cfg.as_dict()["contact_law"], "hooke")
        self.assertEqual(grandis.SiloConfig(**cfg.as_dict()), cfg)
        self.assertIn("contact_law='hooke'", repr(cfg))
        r = cfg.run()
        ref = cli_json("dem", "--grains", "100", "--t-max", "0.3", "--seed", "3", "--contact-law", "hooke",
                       "--characteristic-velocity", "0.5", "--Mp", "0.05", "--piston-end-height", "0.002")
        self.assertEqual(ref["contact_law"], "hooke")
        for key in ("fill_height", "discharge_time", "discharged_mass", "dt"):
            self.assertLessEqual(relative(getattr(r, key), ref[key]), 1e-12, key)
        self.assertEqual(r.outcome, ref["outcome"])
        hertz = grandis.SiloConfig(**dict(kw, contact_law="hertz")).run()
        self.assertNotEqual(hertz.fill_height, r.fill_height)  # another law: another packing
        with self.assertRaises(grandis.InvalidParameter) as cm:
            grandis.SiloConfig(contact_law="hookean")
        self.assertEqual(cm.exception.parameter, "contact_law")

    def test_interrupt_stops_the_run_with_its_series(self):
        """SIGINT during a 3000-grain run (a notebook's interrupt): the run stops after the
        current step with outcome 'interrupted', its series so far, and Python's own SIGINT
        handler back in place."""
        script = (
            "import signal, threading, os, grandis\n"
            "before = signal.getsignal(signal.SIGINT)\n"
            "threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
            "r = grandis.SiloConfig(grains=3000).run()\n"
            "print(r.outcome, len(r.t) == len(r.M) > 0, r.stopped_at > 0, signal.getsignal(signal.SIGINT) is before)\n"
        )
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertEqual(out.stdout.split(), ["interrupted", "True", "True", "True"])


class Study(unittest.TestCase):
    """run_study, study_report and read_points: the library's study, as `grandis study` and
    `grandis report` run it (the same files), Ctrl-C saving the running points."""

    TINY = ("defaults d=0.001 rho=2500 grains=40 dt=5e-6 t_max=0.05 sample_interval=0.002 ke_threshold=1e-9 "
            "stall_time=0.05 seeds=1,2,3\ngeometry a Ds=0.008 Do=0.005\nmasses 0 0.005\n")
    RESULTS = os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks", "study", "results")

    def test_run_study_writes_the_programs_points_and_reads_them_back_sealed(self):
        with tempfile.TemporaryDirectory() as d:
            study = os.path.join(d, "tiny.study")
            with open(study, "w") as f:
                f.write(self.TINY)
            mine, theirs = os.path.join(d, "python"), os.path.join(d, "program")
            s = grandis.run_study(study, mine, jobs=2)
            self.assertEqual((s["points"], s["ran"], s["failed"], s["interrupted"]), (6, 6, 0, False))
            subprocess.run([CLI, "study", "--file", study, "--out", theirs, "--jobs", "1"], check=True, capture_output=True)
            points = grandis.read_points(mine)
            self.assertEqual(len(points), 6)
            for p in points:
                with open(os.path.join(theirs, "points", p["id"] + ".csv")) as f:
                    header = f.readline().strip().split(",")
                self.assertEqual(sorted(p["series"]), sorted(header))
                with open(p["csv_path"]) as a, open(os.path.join(theirs, "points", p["id"] + ".csv")) as b:
                    self.assertEqual(a.read(), b.read())
                self.assertEqual(p["json"]["id"], p["id"])
            # finished: skipped; a tampered point: refused by read_points, run again by run_study
            self.assertEqual(grandis.run_study(study, mine)["skipped"], 6)
            path = points[0]["json_path"]
            with open(path) as f:
                text = f.read()
            with open(path, "w") as f:
                f.write(text.replace('"settled": ', '"settled":  ', 1))
            with self.assertRaisesRegex(grandis.InvalidParameter, "does not match its check"):
                grandis.read_points(mine)
            again = grandis.run_study(study, mine)
            self.assertEqual((again["rerun_damaged"], again["ran"]), (1, 1))
            self.assertIn("running it again", again["notes"][0])
            self.assertEqual(len(grandis.read_points(mine)), 6)

    def test_bad_study_file_names_the_line_and_field(self):
        with tempfile.TemporaryDirectory() as d:
            study = os.path.join(d, "bad.study")
            with open(study, "w") as f:
                f.write("geometry g12 Ds=-0.012 Do=0.006\nmasses 0.5\n")
            with self.assertRaisesRegex(grandis.InvalidParameter, r"bad.study:1: field Ds = -0.012 is invalid: valid range is \(0, inf\) m"):
                grandis.run_study(study, os.path.join(d, "out"))
            self.assertFalse(os.path.exists(os.path.join(d, "out")))

    def test_interrupt_saves_the_running_points_and_the_same_call_goes_on(self):
        with tempfile.TemporaryDirectory() as d:
            study = os.path.join(d, "tiny.study")
            with open(study, "w") as f:
                f.write(self.TINY.replace("t_max=0.05", "t_max=0.3"))
            script = (
                "import signal, threading, os, sys, grandis\n"
                "before = signal.getsignal(signal.SIGINT)\n"
                "threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
                "s = grandis.run_study(sys.argv[1], sys.argv[2], jobs=2, checkpoint_wall=0.01)\n"
                "print(s['interrupted'], s['left'] > 0, signal.getsignal(signal.SIGINT) is before)\n"
            )
            out = subprocess.run([sys.executable, "-c", script, study, os.path.join(d, "out")], capture_output=True, text=True,
                                 timeout=300)
            self.assertEqual(out.returncode, 0, out.stderr)
            self.assertEqual(out.stdout.split(), ["True", "True", "True"])
            s = grandis.run_study(study, os.path.join(d, "out"), jobs=2)
            self.assertFalse(s["interrupted"])
            self.assertEqual(s["ran"] + s["skipped"], 6)

    def test_study_report_is_the_programs_report(self):
        with tempfile.TemporaryDirectory() as d:
            r = grandis.study_report(self.RESULTS, os.path.join(d, "python"))
            subprocess.run([CLI, "report", "--study", self.RESULTS, "--out", os.path.join(d, "program")], check=True,
                           capture_output=True)
            for name in sorted(os.listdir(os.path.join(d, "program"))):
                with self.subTest(file=name), open(os.path.join(d, "python", name)) as a, \
                        open(os.path.join(d, "program", name)) as b:
                    self.assertEqual(a.read(), b.read())
            with open(os.path.join(d, "program", "fits.json")) as f:
                self.assertEqual(r["fits"], json.load(f))
            self.assertEqual(r["Q_free"]["value"], r["fits"]["Q_free_kg_per_s"]["value"])
            fig3 = [e for e in r["exponents"] if e["figure"].startswith("Fig. 3") and e["quantity"] == "Q_end vs P"][0]
            self.assertEqual(fig3["exponent"], r["fits"]["fig3_pressure"]["Q_end_high_pressure"]["exponent"]["value"])
            self.assertIsNone(r["twin"])
            self.assertEqual(len(r["points"]), r["fits"]["points"])
            p = r["points"][0]
            self.assertEqual(len(p["rates"]["t"]), len(p["rates"]["Q"]))
            twin = grandis.study_report(self.RESULTS, twin=self.RESULTS)
            for e in twin["twin"]["exponents"]:
                if e["difference"] is not None:
                    self.assertEqual(e["difference"]["value"], 0)
            with self.assertRaisesRegex(grandis.InvalidParameter, "reference"):
                grandis.study_report(self.RESULTS, reference="nope")


class ParameterTable(unittest.TestCase):
    """Every scene parameter of the table (grandis.scene_parameters(), core/scene_parameters.hpp)
    round-trips through its Python keyword, the program's flag and its JSON key, and a value
    outside its range is refused naming it in each."""

    def test_every_parameter_round_trips(self):
        table = grandis.scene_parameters()
        self.assertEqual([p["name"] for p in table], list(grandis.Scene().as_dict()))
        # the stubs' keywords (__init__.pyi, which editors read) are the table's, with its defaults
        signature = inspect.signature(grandis.Scene).parameters
        self.assertEqual({k: v.default for k, v in signature.items()}, {p["name"]: p["default"] for p in table})
        for p in table:
            with self.subTest(name=p["name"]):
                self.assertEqual(getattr(grandis.Scene(), p["name"]), p["default"])
                value = 0.9 * p["default"]  # inside every range and every rule between fields
                s = grandis.Scene(**{p["name"]: value})
                self.assertEqual(getattr(s, p["name"]), value)
                self.assertEqual(s.as_dict()[p["name"]], value)
                if p["theory"]:  # predict prints every parameter of the theory under its key
                    out = cli_json("predict", p["flag"], repr(value))
                    self.assertEqual(out[p["key"]], value)
                self.assertIn(p["range"], getattr(grandis.Scene, p["name"]).__doc__)

    def test_a_value_outside_the_range_is_refused_naming_the_parameter(self):
        for p in grandis.scene_parameters():
            bad = p["lower"] - 1 if p["lower_closed"] else p["lower"]
            with self.subTest(name=p["name"], value=bad):
                with self.assertRaises(grandis.InvalidParameter) as cm:
                    grandis.Scene(**{p["name"]: bad})
                self.assertEqual(cm.exception.parameter, p["name"])
                self.assertEqual(cm.exception.valid_range, p["range"])
                command = "predict" if p["theory"] else "dem"
                out = subprocess.run([CLI, command, p["flag"], repr(bad)], capture_output=True, text=True)
                self.assertEqual(out.returncode, 2)
                self.assertEqual(out.stdout, "")
                self.assertIn(p["flag"] + " = ", out.stderr)
                self.assertIn(p["range"], out.stderr)


class Fit(unittest.TestCase):
    """fit_exponential_rate recovers known parameters from synthetic Q(M)."""

    def test_exact_samples(self):
        rng = random.Random(5)
        for _ in range(10):
            law = grandis.ExponentialRate(initial_rate=rng.uniform(1e-3, 1e-2),
                                          final_rate=rng.uniform(1e-2, 1e-1),
                                          decay_mass=rng.uniform(0.02, 0.5))
            m = np.linspace(0, 5 * law.decay_mass, 80)
            fit = grandis.fit_exponential_rate(m, law(m))
            self.assertEqual(fit.outcome, "converged", fit.reason)
            self.assertEqual(fit.samples, 80)
            for key in ("initial_rate", "final_rate", "decay_mass"):
                self.assertLessEqual(relative(getattr(fit.law, key), getattr(law, key)), 1e-6, key)
                self.assertLessEqual(relative(getattr(fit, key).value, getattr(law, key)), 1e-6, key)
            self.assertLessEqual(fit.residual_standard_deviation, 1e-9 * law.final_rate)
            self.assertIn("converged", repr(fit))

    def test_noisy_samples(self):
        """1% Gaussian noise on 400 samples: the parameters within 3%, and weights given as
        rate_sd (the noise's own sd) give a residual sd near 1."""
        law = grandis.ExponentialRate(initial_rate=2e-3, final_rate=3.6e-2, decay_mass=0.05)
        m = np.linspace(0, 0.5, 400)
        noise = np.random.default_rng(11).normal(0, 0.01, m.size)
        fit = grandis.fit_exponential_rate(m, law(m) * (1 + noise))
        for key in ("initial_rate", "final_rate", "decay_mass"):
            self.assertLessEqual(relative(getattr(fit.law, key), getattr(law, key)), 0.03, key)
        weighted = grandis.fit_exponential_rate(m, law(m) * (1 + noise), rate_sd=0.01 * law(m))
        self.assertEqual(weighted.outcome, "converged", weighted.reason)
        self.assertLessEqual(abs(weighted.residual_standard_deviation - 1), 0.15)

    def test_fit_of_a_discharge_gives_its_end_rates(self):
        """A discharge's own Q(M) fitted: Q_end of the fit is Eq. (eq-q-inf)'s within 8%.
        The theory's Q(M) is not exactly the paper's exponential, and the time grid's last
        point is at M = 0.014 kg: the fit extrapolates to M = 0."""
        s = grandis.Scene()
        r = grandis.discharge(s, 0.5, model="quasi-static", grid=400)
        moving = r.Q > 0
        fit = grandis.fit_exponential_rate(r.M[moving], r.Q[moving])
        self.assertEqual(fit.outcome, "converged", fit.reason)
        self.assertLessEqual(relative(fit.law.final_rate, grandis.final_rate(s).flow_rate), 0.08)

    def test_fit_with_intervals_covers_the_truth_and_says_when_it_cannot(self):
        """The 95 % intervals (analysis/fits.hpp): on noisy samples of a known exponential
        they cover the true parameters in about 95 % of 200 seeded trials (binomial band
        88-99.5 %); a flat Q(M) has no decay to find and is reported not identifiable, with
        no estimates and no law."""
        law = grandis.ExponentialRate(initial_rate=3e-3, final_rate=9e-3, decay_mass=2e-3)
        m = np.linspace(0, 0.01, 60)
        rng = np.random.default_rng(2026)
        covered = 0
        for _ in range(200):
            fit = grandis.fit_exponential_rate(m, law(m) + rng.normal(0, 2e-4, m.size))
            self.assertEqual(fit.outcome, "converged", fit.reason)
            covered += fit.final_rate.covers(law.final_rate)
        self.assertGreaterEqual(covered, 176)
        self.assertLessEqual(covered, 199)
        flat = grandis.fit_exponential_rate(m, 3e-3 + rng.normal(0, 2e-5, m.size))
        self.assertEqual(flat.outcome, "not_identifiable")
        self.assertTrue(flat.reason)
        self.assertIsNone(flat.final_rate)
        self.assertIsNone(flat.law)
        few = grandis.fit_exponential_rate([1.0, 2.0], [1.0, 2.0])
        self.assertEqual(few.outcome, "too_few_points")

    def test_fit_discharge_log_recovers_an_exact_discharge(self):
        """fit_discharge_log on an exact exponential discharge (M(t) in closed form, the
        same construction as tests/analysis): the nominal window's estimates within 0.3 %
        of the law, every window's fit converges, and the spread over the windows is of the
        size of the window's bias (tiny); bad input raises InvalidParameter."""
        q_ini, q_end, decay, m0 = 2e-3, 1e-2, 2e-3, 1e-2
        a = q_end - q_ini
        u0 = np.exp(-m0 / decay)
        g0 = u0 / (a * u0 + q_ini)
        t = np.arange(0, 5, 1e-3)
        g = g0 * np.exp(q_ini * t / decay)
        keep = a * g < 1
        u = q_ini * g[keep] / (1 - a * g[keep])
        keep2 = u < 1
        t, u = t[keep][keep2], u[keep2]
        mass = -decay * np.log(u)
        law_q = grandis.ExponentialRate(initial_rate=q_ini, final_rate=q_end, decay_mass=decay)
        f = grandis.fit_discharge_log(t, m0 - mass, mass, window=0.05)
        self.assertEqual(f.fit.outcome, "converged", f.fit.reason)
        self.assertEqual(f.converged, 3)
        self.assertEqual(len(f.windows), 3)
        self.assertLessEqual(relative(f.fit.final_rate.value, q_end), 3e-3)
        self.assertLessEqual(relative(f.fit.initial_rate.value, q_ini), 3e-3)
        self.assertGreater(f.final_rate_half_range, 0)
        self.assertLess(f.final_rate_half_range, 3e-3 * q_end)
        # every window's fit and rates: the first is the nominal one, and the half range is
        # half of max - min of the windows' Q_end
        self.assertEqual(len(f.fits), 3)
        self.assertEqual(len(f.window_rates), 3)
        self.assertEqual(f.fits[0].final_rate.value, f.fit.final_rate.value)
        self.assertTrue(np.array_equal(f.window_rates[0]["flow_rate"], f.rates["flow_rate"]))
        q_ends = [w.final_rate.value for w in f.fits]
        self.assertLessEqual(relative(0.5 * (max(q_ends) - min(q_ends)), f.final_rate_half_range), 1e-12)
        for w, r in zip(f.windows, f.window_rates):
            # a longer window, fewer disjoint windows over the same log
            self.assertLessEqual(abs(len(r["mass"]) * w - len(f.rates["mass"]) * f.windows[0]), 2 * w + 2 * f.windows[0])
        rates = f.rates
        self.assertEqual(len(rates["mass"]), len(rates["flow_rate"]))
        # the windows' rates lie on the law to the window's averaging
        self.assertLessEqual(np.max(np.abs(rates["flow_rate"] / law_q(rates["mass"]) - 1)), 1e-2)
        with self.assertRaises(grandis.InvalidParameter):
            grandis.fit_discharge_log(t, m0 - mass, mass, window=0.05, window_spread=1.5)
        with self.assertRaises(grandis.InvalidParameter):
            grandis.fit_discharge_log(t, m0 - mass, mass, window=1e-4)


def discharge_of(args):
    """One point of a multiprocessing sweep: a pickled scene in, a pickled result out."""
    scene, m0 = args
    return grandis.discharge(scene, m0, rtol=1e-6)


def parameter_names(function):
    """The parameter names the compiled function declares (the first line of pybind11's docstring)."""
    line = (function.__wrapped__.__doc__ or "").splitlines()[0]
    return re.findall(r"(?:\(|, )(\w+): ", line) + (["**kwargs"] if ", **kwargs)" in line else [])


class Package(unittest.TestCase):
    """The package around the compiled module: version, signatures, arrays, pickling, equality, reprs."""

    def test_version_is_the_projects(self):
        self.assertRegex(grandis.__version__, r"^[0-9]+\.[0-9]+\.[0-9]+$")
        out = subprocess.run([CLI, "--version"], check=True, capture_output=True, text=True).stdout
        self.assertIn(grandis.__version__, out)
        self.assertTrue(os.path.isfile(os.path.join(os.path.dirname(grandis.__file__), "py.typed")))

    def test_signatures_are_the_stubs_and_the_stubs_the_module(self):
        # the constructors: every keyword with its default, as the compiled classes have them
        scene = inspect.signature(grandis.Scene)
        self.assertEqual({k: p.default for k, p in scene.parameters.items()}, grandis.Scene().as_dict())
        self.assertTrue(all(p.kind is p.KEYWORD_ONLY for p in scene.parameters.values()))
        silo = inspect.signature(grandis.SiloConfig)
        self.assertEqual({k: p.default for k, p in silo.parameters.items()}, grandis.SiloConfig().as_dict())
        self.assertEqual(list(inspect.signature(grandis.Closure).parameters),
                         ["tan_phi", "B", "mu_o", "alpha", "beta", "gamma"])
        self.assertEqual(list(inspect.signature(grandis.ExponentialRate).parameters),
                         ["initial_rate", "final_rate", "decay_mass"])
        replace = inspect.signature(grandis.Scene().replace)
        self.assertEqual(list(replace.parameters), list(grandis.Scene().as_dict()))
        # every public function and method of the module: the stubs' parameters in the module's order
        for name in grandis.__all__:
            obj = getattr(grandis, name)
            if inspect.isfunction(obj):
                with self.subTest(function=name):
                    self.assertEqual(list(inspect.signature(obj).parameters), parameter_names(obj))
            elif isinstance(obj, type) and not issubclass(obj, BaseException):
                for attr, member in vars(obj).items():
                    if inspect.isfunction(member) or isinstance(member, staticmethod):
                        function = getattr(obj, attr)
                        if not hasattr(function, "__wrapped__"):
                            continue
                        with self.subTest(method=f"{name}.{attr}"):
                            names = parameter_names(function)
                            if names[-1:] == ["**kwargs"]:  # **kwargs in C++: the stub names them (replace)
                                continue
                            self.assertEqual(list(inspect.signature(function).parameters), names)
        discharge = inspect.signature(grandis.discharge)
        self.assertEqual(discharge.parameters["solver"].default, "auto")
        self.assertIs(discharge.parameters["model"].kind, inspect.Parameter.KEYWORD_ONLY)
        self.assertIs(inspect.signature(grandis.discharge).bind(grandis.Scene(), 0.5).signature, discharge)
        # nothing public is left without a stub
        with open(os.path.join(os.path.dirname(grandis.__file__), "__init__.pyi")) as f:
            stub = f.read()
        for name in grandis.__all__:
            with self.subTest(stub=name):
                self.assertRegex(stub, rf"(?m)^(class|def) {name}\b|^{name}: ")

    def test_rates_take_arrays_element_by_element(self):
        rng = random.Random(77)
        for _ in range(4):
            kw, m0 = random_scene(rng)
            s = grandis.Scene(**kw)
            masses = np.array([0.0, 0.5 * m0, m0, 3 * m0, 1e-9])
            for function in (grandis.initial_rate, grandis.quasi_static_rate):
                for closure in (None, "hagen"):
                    with self.subTest(function=function.__name__, closure=closure):
                        r = function(s, masses, closure=closure)
                        self.assertIsInstance(r, grandis.RateResults)
                        self.assertEqual(r.flow_rate.shape, masses.shape)
                        for i, m in enumerate(masses):
                            one = function(s, float(m), closure=closure)
                            self.assertEqual(r.flow_rate[i], one.flow_rate)
                            self.assertEqual(r.head[i], one.head)
                            self.assertEqual(bool(r.flowing[i]), one.flowing)
                            self.assertEqual(repr(r[i]), repr(one))
                        self.assertTrue(np.array_equal(np.asarray(r), r.flow_rate))
                        self.assertTrue(np.array_equal(r.arrested, ~r.flowing))
                        # lists, 2-D arrays and integers too; a bool array is no mass
                        self.assertTrue(np.array_equal(function(s, list(masses), closure=closure).flow_rate, r.flow_rate))
                        grid = function(s, masses.reshape(5, 1), closure=closure)
                        self.assertEqual(grid.shape, (5, 1))
                        self.assertEqual(function(s, [1, 2]).flow_rate[1], function(s, 2.0).flow_rate)
                        self.assertIsInstance(function(s, np.float64(0.5)), grandis.RateResult)
                        self.assertIsInstance(function(s, np.array(0.5)), grandis.RateResult)
            self.assertTrue(np.array_equal(grandis.quasi_static_rate(s, masses).flow_rate,
                                           grandis.quasi_static_rates(s, masses)))
        s = grandis.Scene()
        with self.assertRaises(TypeError) as cm:
            grandis.initial_rate(s, np.array([True, False]))
        self.assertIn("mass", str(cm.exception))
        with self.assertRaises(TypeError):
            grandis.quasi_static_rate(s, ["a", "b"])
        with self.assertRaises(grandis.InvalidParameter) as cm:
            grandis.initial_rate(s, [0.5, float("nan")])
        self.assertEqual(cm.exception.parameter, "mass")
        with self.assertRaises(grandis.InvalidParameter):
            grandis.quasi_static_rate(s, np.array([-1.0]))
        self.assertEqual(len(grandis.initial_rate(s, [])), 0)

    def test_scene_equality_hash_and_pickle(self):
        self.assertEqual(grandis.Scene(), grandis.Scene())
        self.assertEqual(grandis.Scene(piston_mass=2), grandis.Scene().replace(piston_mass=2.0))
        self.assertNotEqual(grandis.Scene(), grandis.Scene(piston_mass=2))
        self.assertNotEqual(grandis.Scene(), "a scene")
        self.assertEqual(len({grandis.Scene(), grandis.Scene(), grandis.Scene(k=1.5)}), 2)
        s = grandis.Scene(piston_mass=3.25, silo_diameter=0.05, outlet_density_ratio=0.45)
        for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
            t = pickle.loads(pickle.dumps(s, protocol))
            self.assertEqual(t, s)
            self.assertEqual(t.as_dict(), s.as_dict())
        self.assertEqual(grandis.Scene(**s.as_dict()), s)
        self.assertEqual(eval(repr(s), {"grandis": grandis}), s)
        self.assertEqual(copy.deepcopy(s), s)
        self.assertEqual(type(s).__module__, "grandis")
        c = grandis.Closure.hagen(0.2, 0.7)
        self.assertEqual(pickle.loads(pickle.dumps(c)), c)
        self.assertEqual(eval(repr(c), {"grandis": grandis}), c)
        r = grandis.initial_rate(s, 0.5)
        self.assertEqual(repr(pickle.loads(pickle.dumps(r))), repr(r))
        rs = grandis.quasi_static_rate(s, np.linspace(0, 1, 5))
        self.assertTrue(np.array_equal(pickle.loads(pickle.dumps(rs)).head, rs.head))

    def test_multiprocessing_sweep(self):
        scenes = [(grandis.Scene(piston_mass=mp), 0.3) for mp in (0.0, 2.0, 6.0)]
        with multiprocessing.get_context("spawn").Pool(2) as pool:
            results = pool.map(discharge_of, scenes)
        for (scene, m0), r in zip(scenes, results):
            here = discharge_of((scene, m0))
            self.assertEqual((r.model, r.solver, r.end, r.steps), (here.model, here.solver, here.end, here.steps))
            self.assertEqual(r.discharge_time, here.discharge_time)
            self.assertTrue(np.array_equal(r.M, here.M))
            self.assertTrue(np.array_equal(r.dQdt, here.dQdt))
            self.assertEqual(repr(r), repr(here))

    def test_model_and_solver_names_of_the_program_and_of_python(self):
        s = grandis.Scene()
        reference = grandis.discharge(s, 0.5, grid=5)
        for model in ("auto", "automatic"):
            for solver in ("auto", "automatic"):
                r = grandis.discharge(s, 0.5, model=model, solver=solver, grid=5)
                self.assertEqual((r.model, r.solver, r.discharge_time), (reference.model, reference.solver,
                                                                         reference.discharge_time))
        self.assertEqual(grandis.discharge(s, 0.5, model="quasi_static", grid=5).discharge_time,
                         grandis.discharge(s, 0.5, model="quasi-static", grid=5).discharge_time)
        self.assertEqual(grandis.discharge_balance(s, 0.5, solver="automatic", grid=5).discharge_time,
                         grandis.discharge_balance(s, 0.5, solver="auto", grid=5).discharge_time)

    def test_silo_config_repr_equality_and_pickle(self):
        self.assertEqual(repr(grandis.SiloConfig()), "grandis.SiloConfig()")
        c = grandis.SiloConfig(grains=300, t_max=0.5, seed=2**64 - 1, reinsert=True, out_dir="runs/a")
        self.assertEqual(repr(c), "grandis.SiloConfig(t_max=0.5, grains=300, seed=18446744073709551615, "
                                  "reinsert=True, out_dir='runs/a')")
        self.assertEqual(eval(repr(c), {"grandis": grandis}), c)
        self.assertEqual(grandis.SiloConfig(**c.as_dict()), c)
        self.assertEqual(pickle.loads(pickle.dumps(c)), c)
        self.assertEqual(grandis.SiloConfig(), grandis.SiloConfig())
        self.assertNotEqual(grandis.SiloConfig(), grandis.SiloConfig(seed=2))
        self.assertEqual(hash(grandis.SiloConfig(grains=5)), hash(grandis.SiloConfig(grains=5)))
        self.assertEqual(c.scene, grandis.SiloConfig(grains=300).scene)

    def test_dem_result_repr(self):
        d = grandis.SiloConfig(grains=20, t_max=0.05).run()
        text = repr(d)
        self.assertTrue(text.startswith("grandis.DemResult(outcome="), text)
        self.assertIn(f"grains={d.grains}", text)
        self.assertIn(f"rows={len(d.t)}", text)
        self.assertEqual(d.config, grandis.SiloConfig(grains=20, t_max=0.05))


DOC = os.environ.get("GRANDIS_PYTHON_DOC",
                     os.path.join(os.path.dirname(__file__), "..", "..", "docs", "python.md"))

# The values a comment of docs/python.md starts with: `# 0.001965 kg/s: ...`, `# (0.03, 0.006)`,
# `# ('inertial', 'emptied', 178.488 s)`, numbers with or without their unit, quoted strings,
# None, True and False, up to the first other word.
VALUE_TOKEN = re.compile(r"""\s*(?:(?P<str>'[^']*'|"[^"]*")|(?P<num>-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)(?![\w.])"""
                         r"""|(?P<const>None|True|False)\b|(?P<unit>kg/m\^3|kg/s|kg|Pa|m|s|W|J)\b|(?P<punct>[(),]))""")


def quoted_values(comment):
    """The values a comment starts with, as ("num", text), ("str", text) or ("const", value)."""
    values, pos = [], 0
    while True:
        m = VALUE_TOKEN.match(comment, pos)
        if not m:
            return values
        pos = m.end()
        if m.group("str"):
            values.append(("str", m.group("str")[1:-1]))
        elif m.group("num"):
            values.append(("num", m.group("num")))
        elif m.group("const"):
            values.append(("const", {"None": None, "True": True, "False": False}[m.group("const")]))


def shown_as(quoted, actual):
    """Whether `actual` shows as the quoted value, a number rounded to the digits quoted."""
    kind, value = quoted
    if kind == "str":
        return actual == value
    if kind == "const":
        return actual is value or (value is not None and isinstance(actual, (bool, np.bool_)) and bool(actual) == value)
    if isinstance(actual, (bool, np.bool_)) or not isinstance(actual, (int, float, np.number)):
        return False
    mantissa, _, exponent = value.lower().partition("e")
    if "." not in mantissa and not exponent:
        return float(value) == actual
    unit = 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))
    return abs(float(actual) - float(value)) <= unit / 2 * (1 + 1e-9)


def flat_values(value):
    """A result as the list of values a comment shows: a tuple's elements, a rate's flow_rate."""
    items = list(value) if isinstance(value, tuple) else [value]
    return [v.flow_rate if hasattr(v, "flow_rate") and not isinstance(v, (int, float)) else v for v in items]


def split_comment(line):
    """A line of Python as (code, "#", comment), or (line, "", "") without a comment."""
    try:
        for token in tokenize.generate_tokens(io.StringIO(line.strip() + "\n").readline):
            if token.type == tokenize.COMMENT:
                at = len(line) - len(line.lstrip()) + token.start[1]
                return line[:at], "#", line[at + 1:]
    except (tokenize.TokenError, SyntaxError):  # a line that continues on the next one
        pass
    return line, "", ""


def doc_blocks(text):
    """The ```python blocks of a page, as lists of lines."""
    return [b.split("```", 1)[0].split("\n") for b in text.split("```python\n")[1:]]


def checked_output_block(text, marker):
    """The indented block after the line `marker`, without its indentation."""
    lines = text.split("\n")
    i = lines.index(marker) + 1
    while not lines[i].strip():
        i += 1
    block = []
    while i < len(lines) and (lines[i].startswith("    ") or (not lines[i].strip() and lines[i + 1].startswith("    "))):
        block.append(lines[i][4:])
        i += 1
    return block


class Example(unittest.TestCase):
    """The examples of docs/python.md run: its code blocks, the values their comments show
    and the figure's script with what it prints."""

    def test_doc_code_blocks_run(self):
        """The blocks run in order as one script. A top-level line `EXPR  # VALUES...` (or
        `NAME = EXPR  # VALUES`) gives the values its comment starts with, to the digits shown;
        the lines `print(...)  # TEXT` print TEXT, in order."""
        with open(DOC) as f:
            text = f.read()
        blocks = doc_blocks(text)
        self.assertGreaterEqual(len(blocks), 5)
        script, expected, printed = [], {}, []
        for line in (line for block in blocks for line in block):
            code, sep, comment = split_comment(line)
            values = quoted_values(comment) if sep else []
            if sep and code.lstrip().startswith("print("):
                printed.append(comment.strip())
            elif values and not code.startswith((" ", "\t")):
                tree = ast.parse(code.strip()).body[0]
                expected[len(script)] = (line, values)
                if isinstance(tree, ast.Assign) and len(tree.targets) == 1 and isinstance(tree.targets[0], ast.Name):
                    line = f"{code.rstrip()}; __doc_value__({len(script)}, {tree.targets[0].id})"
                else:
                    line = f"__doc_value__({len(script)}, ({code.strip()}))"
            script.append(line)
        self.assertGreaterEqual(len(expected), 10)
        self.assertGreaterEqual(len(printed), 2)
        got = {}
        namespace = {"__doc_value__": lambda n, value: got.__setitem__(n, value)}
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile("\n".join(script), DOC, "exec"), namespace)
        self.assertEqual(namespace["r"].end, "emptied")
        for n, (line, values) in expected.items():
            with self.subTest(line=line):
                actual = flat_values(got[n])
                self.assertEqual(len(actual), len(values), (line, actual))
                for quoted, value in zip(values, actual):
                    self.assertTrue(shown_as(quoted, value), f"{line}: shows {quoted[1]!r}, the line gives {value!r}")
        self.assertEqual(out.getvalue().splitlines(), printed)

    def test_quoted_values(self):
        """The reading of the comments fails where it should."""
        self.assertEqual(quoted_values(" (0.03, 0.006): read-only"), [("num", "0.03"), ("num", "0.006")])
        self.assertEqual(quoted_values(" Q_ini at M = 0.5 kg"), [])
        self.assertEqual(quoted_values(" 0.003266 kg/s, Beverloo 0.58"), [("num", "0.003266")])
        self.assertEqual(quoted_values(" ('t_max', 0.0003466 kg/s, None): x"),
                         [("str", "t_max"), ("num", "0.0003466"), ("const", None)])
        self.assertTrue(shown_as(("num", "178.488"), 178.48802))
        self.assertFalse(shown_as(("num", "178.472"), 178.48802))
        self.assertFalse(shown_as(("num", "0"), 1e-9))
        self.assertFalse(shown_as(("const", None), 0.41))
        self.assertFalse(shown_as(("num", "0.41"), None))

    def test_discharge_plot_runs(self):
        """The figure's script writes a PNG and prints what docs/python.md shows."""
        script = os.path.join(EXAMPLES, "discharge_plot.py")
        with open(DOC) as f:
            shown = checked_output_block(f.read(), "<!-- output checked by the test python_grandis -->")
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "discharge.png")
            env = dict(os.environ, MPLBACKEND="Agg")
            p = subprocess.run([sys.executable, script, "--out", out], check=True, env=env, timeout=120,
                               capture_output=True, text=True)
            with open(out, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertEqual(p.stdout.replace(out, "/tmp/python_discharge.png").splitlines(), shown)


if __name__ == "__main__":
    unittest.main()
