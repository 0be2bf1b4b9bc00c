"""The design's bound on laser time: what the design itself makes the laser do, whatever the plan.

It is worked out from the sheet maps, the stages, the process and the profiles, never from
the ops, so a planner that does more than it must shows as a job time above it
(``job time / bound``; ``benchmarks/bench_job_time.py`` splits up the difference):

- **severs**: every boundary between two labels in a sheet (``Segment.required``) must be
  severed in the stage that lays that sheet on, and the laser cuts from the top down: where
  boundaries of several sheets lie on one line, one cut through the lowest of them severs
  them all, through it and every sheet above it in the stage (docs/process.md: a cut severs
  ``k..top``). Each piece of boundary is counted once, at the time per mm of that cut (a
  weld of the same sheets, if the profile's measured weld speed were faster: never for the
  speed model, whose welds go deeper);
- **releases**: that cut fuses its sheets together on both sides (interfaces ``k..top-1``);
  where the labels right beside the line differ across one of them (a body over surplus,
  two bodies), docs/process.md has no other way to part them than a release through the sheets
  above that interface, along the cut. Counted at the release's own depth, the length of
  the boundary less ``release_offset`` times its turning (an offset path on the inside of
  a turn is that much shorter);
- **welds**: a weld the user asked for (``stack.weld(strength=)``, ``extras["weld_requests"]``)
  needs its length in the overlap; what cuts through the interface already fuse there (the
  body on both sheets beside them) counts, the rest costs at least what a weld takes more
  than a cut through the same sheets.

Speeds are the ones the pens get (the speed model, on the machine's speed steps and passes,
``pens.deliver``); travel, pierces and acceleration are left out (at least zero), and so
are heals, which a design needs only where a stage's top sheet is severed through a body.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from shapely.geometry import LineString, Polygon

from ..model.sheetmap import design_memo
from ..plan.arrangement import NEAR, Arrangement, Segment
from ..plan.stage import fusion_kind
from .pens import deliver

if TYPE_CHECKING:
    from ..machine.profiles import Machine, Material
    from .job import Job


@dataclass(frozen=True)
class DesignBound:
    """Seconds of laser time the design needs at least, by what forces them, and the lengths.

    Attributes:
        severs: seconds severing every boundary once, at its shallowest cut.
        releases: seconds of the releases those cuts force.
        welds: seconds that asked-for welds add over the cuts.
        sever_mm, release_mm, weld_mm: the lengths counted.
    """

    severs: float = 0.0
    releases: float = 0.0
    welds: float = 0.0
    sever_mm: float = 0.0
    release_mm: float = 0.0
    weld_mm: float = 0.0

    @property
    def seconds(self) -> float:
        return self.severs + self.releases + self.welds

    def to_dict(self) -> dict:
        return {
            "seconds": round(self.seconds, 1),
            "severs": round(self.severs, 1),
            "releases": round(self.releases, 1),
            "welds": round(self.welds, 1),
            "sever_mm": round(self.sever_mm, 1),
            "release_mm": round(self.release_mm, 1),
            "weld_mm": round(self.weld_mm, 1),
        }


@dataclass(frozen=True)
class _Line:
    """A piece of one stage's boundaries, as the bound needs it."""

    stage: int
    top: int
    geometry: LineString
    k: int  # the lowest new sheet it must sever
    releases: tuple[tuple[int, float], ...]  # (lowest sheet released, length) per side that needs one
    sides: tuple[tuple, tuple]  # the labels per sheet left and right of it

    @property
    def length(self) -> float:
        return self.geometry.length

    def welds(self, body: str, interface: int) -> bool:
        """Its cut fuses ``body`` to itself at ``interface`` on one side (at least)."""
        return self.k <= interface < self.top and any(
            side[interface] == side[interface + 1] == body for side in self.sides
        )


def design_bound(job: Job, machine: Machine, material: Material) -> DesignBound:
    """The bound of ``job``'s design (its sheet maps, stages and weld requests) on ``machine``."""
    thickness = [m.thickness for m in job.sheet_maps]
    p = job.process

    @functools.cache
    def per_mm(kind: str, k: int, top: int) -> float:
        """Seconds per mm of a pen of ``kind`` through sheets ``k..top`` (into ``k - 1`` for a weld)."""
        top_first = [thickness[i] for i in range(top, k - 1, -1)]
        if kind == "weld":
            speed = material.speed.weld(top_first, thickness[k - 1], p.weld_depth)
        else:
            speed = material.speed.cut(top_first)
        run_speed, _, passes = deliver(speed, material.power, machine)
        return passes / run_speed

    def sever(k: int, top: int) -> float:
        cut = per_mm("cut", k, top)
        return min(cut, per_mm("weld", k, top)) if k >= 1 else cut

    severs = releases = sever_mm = release_mm = 0.0
    lines = _lines(job)
    for line in lines:
        severs += line.length * sever(line.k, line.top)
        sever_mm += line.length
        for low, length in line.releases:
            releases += length * per_mm("cut", low, line.top)
            release_mm += length
    welds, weld_mm = _welds(job, lines, per_mm)
    return DesignBound(severs, releases, welds, sever_mm, release_mm, weld_mm)


def _lines(job: Job) -> list[_Line]:
    """Every stage's boundary pieces, worked out once per design and stages (they do not
    depend on the machine). Kept on the top sheet map, so they live as long as the design:
    a compile's estimates and plans are each another Job over the same maps."""
    if not job.sheet_maps:
        return []
    kept = design_memo(job.sheet_maps, ("bound lines", job.process))
    key = tuple((s.index, tuple(s.sheets)) for s in job.stages)
    if key in kept:
        return kept[key]
    out = []
    first_new = 0
    for stage in sorted(job.stages, key=lambda s: s.index):
        arrangement = Arrangement(job.sheet_maps, job.process, stage, first_new)
        for seg in arrangement.segments([], reach=False):
            req = [i for i in seg.required if i >= first_new]
            if req:
                out.append(_line(seg, stage.index, stage.top, min(req), job.process.release_offset))
        first_new = stage.top + 1
    kept[key] = out
    return out


def _line(seg: Segment, stage: int, top: int, k: int, offset: float) -> _Line:
    releases = []
    for labels in (seg.left, seg.right):
        sets = [frozenset({lab}) for lab in labels]
        u = next((i for i in range(k, top) if fusion_kind(sets[i], sets[i + 1]) == "unwanted"), None)
        if u is not None:
            releases.append((u + 1, max(0.0, seg.line.length - offset * _turning(seg.line))))
    return _Line(stage, top, seg.line, k, tuple(releases), (seg.left, seg.right))


def _turning(line: LineString) -> float:
    """Total absolute turning of a polyline (radians), its closing vertex included if closed."""
    c = np.asarray(line.coords)
    if len(c) < 3:
        return 0.0
    d = np.diff(c, axis=0)
    if np.allclose(c[0], c[-1]):
        d = np.vstack([d, d[:1]])
    a = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(a)
    return float(np.abs((turn + math.pi) % (2 * math.pi) - math.pi).sum())


def _welds(job: Job, lines: list[_Line], per_mm) -> tuple[float, float]:
    """Seconds and mm the asked-for welds add: their length, less what cuts through the
    interface fuse for free, at what a weld costs over a cut of the same sheets."""
    requests = job.extras.get("weld_requests", [])
    if not requests:
        return 0.0, 0.0
    top_of = {}
    for stage in sorted(job.stages, key=lambda s: s.index):
        for sheet in stage.sheets:
            top_of.setdefault(sheet, stage.top)
    per_n = job.process.weld_strength_kpa * job.process.joint_width * 1e-3
    body_of = {part: body for body, parts in job.bodies.items() for part in parts}
    seconds = mm = 0.0
    for r in requests:
        lower, upper = r["sheets"]
        body = body_of.get(r["parts"][0])
        if upper not in top_of or len(r.get("region", [])) < 3 or body is None:
            continue
        top = top_of[upper]
        zone = Polygon(r["region"]).buffer(NEAR)
        free = sum(line.geometry.intersection(zone).length for line in lines if line.welds(body, lower))
        need = max(0.0, r["asked_n"] / per_n - free)
        seconds += need * max(0.0, per_mm("weld", upper, top) - per_mm("cut", upper, top))
        mm += need
    return seconds, mm
