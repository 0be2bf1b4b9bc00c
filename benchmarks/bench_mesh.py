"""Benchmark: meshes in. Two figures, each measured in this one run:

1. Slicing an 81,920-face sphere (r = 40 mm) at the mid-heights of 80 sheets of 1 mm:
   stackcad's footprints (``stackcad.model.stairs.footprints``: merging the vertices,
   every section's shapely polygons, simplified and cleaned) against trimesh's own
   ``section_multiplane`` at the same heights with each section's polygons
   (``Path2D.polygons_full``, which needs networkx). The ratio is stackcad's time over
   trimesh's; the target is at most 2. Both take the best of ``RUNS``.
2. Peak memory of ``stackcad.import_mesh`` of a 998,000-face sphere from a binary STL
   (r = 40 mm, 80 sheets of 1 mm), in a child process (its peak resident set, from
   ``resource``, the interpreter and its libraries included): the target is under 1 GB.

Run:  .venv/bin/python benchmarks/bench_mesh.py
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh
from common import table, verdict

from stackcad.model.stairs import TriMesh, footprints

RUNS = 3
TARGET_RATIO = 2.0
TARGET_MB = 1024.0

CHILD = """
import resource, sys, time
t = time.perf_counter()
import stackcad
stack = stackcad.import_mesh(sys.argv[1], thickness=1.0)
print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, len(stack.sheets))
"""


def best(fn, runs: int = RUNS) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def slicing() -> tuple[float, float, int]:
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=40)
    sphere.apply_translation((45, 45, 40))
    boundaries = [float(k) for k in range(81)]
    heights = np.arange(80) + 0.5

    def ours():
        return footprints(TriMesh.of(sphere.vertices, sphere.faces), boundaries, "mid", 0.01)

    def theirs():
        paths = sphere.section_multiplane(plane_origin=(0, 0, 0), plane_normal=(0, 0, 1), heights=heights)
        return [p.polygons_full for p in paths if p is not None]

    got = ours()[0]
    assert len(got) == 80 and len(theirs()) == 80
    return best(ours), best(theirs), len(sphere.faces)


def memory() -> tuple[float, float, int, int]:
    sphere = trimesh.creation.uv_sphere(radius=40, count=[500, 500])  # about a million faces
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sphere.stl"
        sphere.export(path)
        env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent / "src")}
        out = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, env=env, check=True)
    seconds, mb, sheets = out.stdout.split()
    return float(seconds), float(mb), int(sheets), len(sphere.faces)


def main() -> None:
    ours, theirs, faces = slicing()
    ratio = ours / theirs
    print(f"slicing a {faces:,}-face sphere at 80 heights (load {os.getloadavg()[0]:.1f}):")
    print(table(["", "seconds"], [["stackcad footprints", ours], ["trimesh section_multiplane + polygons_full", theirs]]))
    print(f"ratio {ratio:.2f} (target <= {TARGET_RATIO:g}): {verdict(ratio, TARGET_RATIO)}")
    seconds, mb, sheets, faces = memory()
    print(f"import_mesh of a {faces:,}-face STL onto {sheets} sheets: {seconds:.1f} s, peak {mb:.0f} MB "
          f"(target < {TARGET_MB:g} MB): {verdict(mb, TARGET_MB)}")


if __name__ == "__main__":
    main()
