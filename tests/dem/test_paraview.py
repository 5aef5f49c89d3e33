"""ParaView opens `grandis dem`'s frames: dem.pvd and geometry.pvd, read with ParaView's own
PVD reader (paraview.simple.OpenDataFile, offscreen, no display needed).

Usage: pvpython test_paraview.py GRANDIS_CLI WORK_DIR

A tiny run (80 grains, D_s = 6 mm, D_o = 4 mm, a 10 g piston, 0.05 s of discharge, frames
every 10 ms) writes its frames; then, read by ParaView:
- both collections have the run's time steps (those dem.pvd lists, ascending, the same in
  geometry.pvd);
- the first frame (settling, the orifice plugged) holds every grain poured so far, all in
  the silo: as many points as series.csv's grains_in_silo_count of that instant; the last
  one (discharging) the summary's grains less those discharged.csv logs up to its time,
  and its grains above the base are series.csv's grains_in_silo_count of that row;
- every grain field exists with its components (id, radius, diameter, mass, contact_count,
  wall_contact_count: 1; velocity, angular_velocity, force, torque: 3), diameter is twice
  the radius, the ids are distinct, the settled column has contacts;
- the geometry: the side wall and base as 48 quads each, the plug (part 2) in the first
  frame, the piston (part 3) at series.csv's piston height in the last one.
Exits 1 with the reason on a failed check.
"""
import csv
import json
import os
import shutil
import subprocess
import sys

from paraview import servermanager
from paraview.simple import OpenDataFile
from vtkmodules.util.numpy_support import vtk_to_numpy


def fail(message):
    print("FAILED: " + message, file=sys.stderr)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)


def main():
    if len(sys.argv) != 3:
        fail("usage: test_paraview.py GRANDIS_CLI WORK_DIR")
    cli, out = sys.argv[1], sys.argv[2]
    shutil.rmtree(out, ignore_errors=True)
    run = subprocess.run([cli, "dem", "--grains", "80", "--Ds", "0.006", "--Do", "0.004", "--Mp", "0.01",
                          "--t-max", "0.05", "--sample-interval", "0.01", "--vtk-every", "0.01", "--out", out, "--json"],
                         capture_output=True, text=True, check=False)
    check(run.returncode == 0, "grandis dem failed: " + run.stderr)
    summary = json.loads(run.stdout)
    with open(os.path.join(out, "series.csv"), newline="") as f:
        series = list(csv.DictReader(f))
    with open(os.path.join(out, "discharged.csv"), newline="") as f:
        removed = [float(row["t_s"]) for row in csv.DictReader(f)]

    grains = OpenDataFile(os.path.join(out, "dem.pvd"))
    walls = OpenDataFile(os.path.join(out, "geometry.pvd"))
    check(grains is not None and walls is not None, "ParaView has no reader for dem.pvd or geometry.pvd")
    times = list(grains.TimestepValues)
    check(len(times) >= 10, "dem.pvd: %d time steps, expected at least 10" % len(times))
    print("dem.pvd: %d time steps, %g to %g s" % (len(times), times[0], times[-1]))
    check(times == sorted(times), "dem.pvd: time steps not ascending")
    check(list(walls.TimestepValues) == times, "geometry.pvd's time steps differ from dem.pvd's")
    # Frames and rows share the interval: frame k is row k.
    check(len(series) >= len(times), "fewer rows in series.csv than frames")
    for k, t in enumerate(times):
        check(abs(float(series[k]["t_s"]) - t) <= 1e-9 * max(t, 1e-3), "frame %d at %g s, row %d at %s s" % (k, t, k, series[k]["t_s"]))

    def fetch(reader, t):
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        check(data is not None and data.GetClassName() == "vtkPolyData",
              "ParaView read no PolyData at t = %g s" % t)
        return data

    fields = {"id": 1, "radius": 1, "diameter": 1, "mass": 1, "velocity": 3, "angular_velocity": 3, "force": 3,
              "torque": 3, "contact_count": 1, "wall_contact_count": 1}
    dt = summary["dt"]
    last_k = len(times) - 1
    for k in (0, last_k):
        t = times[k]
        d = fetch(grains, t)
        n = d.GetNumberOfPoints()
        points = vtk_to_numpy(d.GetPoints().GetData()) if n > 0 else None
        in_silo = int(series[k]["grains_in_silo_count"])
        print("frame %d (t = %g s, %s): %d points, %d grains in the silo" % (k, t, series[k]["phase"], n, in_silo))
        check(d.GetNumberOfVerts() == n, "frame %d: %d vertices for %d points" % (k, d.GetNumberOfVerts(), n))
        check(n > 0, "frame %d has no points" % k)
        check(int((points[:, 2] > 0).sum()) == in_silo,
              "frame %d: %d points above the base, series.csv says %d grains in the silo" % (k, int((points[:, 2] > 0).sum()), in_silo))
        if k == 0:
            check(series[k]["phase"] == "settling", "frame 0 is not in the settling phase")
            check(n == in_silo, "frame 0: %d points, %d grains in the silo" % (n, in_silo))
        else:
            gone = sum(1 for r in removed if r <= t + 0.5 * dt)
            check(series[k]["phase"] == "discharging", "the last frame is not in the discharge")
            check(gone > 0, "no grain discharged by the last frame")
            check(n == summary["grains"] - gone, "last frame: %d points, the run's %d grains less %d discharged" %
                  (n, summary["grains"], gone))
        pd = d.GetPointData()
        for name, components in fields.items():
            a = pd.GetArray(name)
            check(a is not None, "frame %d: no point field %s" % (k, name))
            check(a.GetNumberOfComponents() == components,
                  "frame %d: %s has %d components, expected %d" % (k, name, a.GetNumberOfComponents(), components))
            check(a.GetNumberOfTuples() == n, "frame %d: %s has %d tuples for %d points" % (k, name, a.GetNumberOfTuples(), n))
        radius, diameter = vtk_to_numpy(pd.GetArray("radius")), vtk_to_numpy(pd.GetArray("diameter"))
        check((diameter == 2 * radius).all(), "frame %d: diameter is not twice the radius" % k)
        check(radius.min() > 0, "frame %d: a radius is not positive" % k)
        ids = vtk_to_numpy(pd.GetArray("id"))
        check(len(set(ids.tolist())) == n, "frame %d: ids repeat" % k)
        pairs = vtk_to_numpy(pd.GetArray("contact_count"))
        check(pairs.min() >= 0 and int(pairs.sum()) % 2 == 0, "frame %d: contact counts are not those of pairs" % k)
        if k == last_k:
            check(pairs.sum() > 0, "the last frame has no contact")
            check(vtk_to_numpy(pd.GetArray("wall_contact_count")).sum() > 0, "the last frame has no wall contact")
            check(abs(vtk_to_numpy(pd.GetArray("force"))).max() > 0, "the last frame has no force")

        g = fetch(walls, t)
        cd = g.GetCellData()
        part = cd.GetArray("part")
        check(part is not None and part.GetNumberOfComponents() == 1, "geometry frame %d: no cell field part" % k)
        parts = vtk_to_numpy(part).tolist()
        check(g.GetNumberOfPolys() == len(parts), "geometry frame %d: %d polygons, %d part values" % (k, g.GetNumberOfPolys(), len(parts)))
        check(parts.count(0) == 48 and parts.count(1) == 48, "geometry frame %d: side wall or base missing" % k)
        print("geometry frame %d: %d points, parts %s" % (k, g.GetNumberOfPoints(), sorted(set(parts))))
        if k == 0:
            check(parts.count(2) == 1 and parts.count(3) == 0, "geometry frame 0: the plug, and no piston, expected")
            check(g.GetNumberOfPoints() == 3 * 48, "geometry frame 0: %d points, expected 144" % g.GetNumberOfPoints())
        else:
            check(parts.count(2) == 0 and parts.count(3) == 1, "last geometry frame: the piston, and no plug, expected")
            check(g.GetNumberOfPoints() == 4 * 48, "last geometry frame: %d points, expected 192" % g.GetNumberOfPoints())
            piston = g.GetCell(parts.index(3))
            z = [g.GetPoint(piston.GetPointId(i))[2] for i in range(piston.GetNumberOfPoints())]
            zp = float(series[k]["piston_z_m"])
            check(all(abs(v - zp) <= 1e-9 * zp for v in z), "the piston disc at z = %g m, series.csv says %g m" % (z[0], zp))
    print("ParaView read dem.pvd and geometry.pvd: all checks passed")
    shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
