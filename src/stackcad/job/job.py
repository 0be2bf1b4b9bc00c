"""Job: the compiled laser job and its intermediate representation, ``job.json``.

A Job holds the design it was compiled from (sheets, bodies, region maps), the stages
and the ordered operations, and the process numbers it was planned with. It can be
re-simulated from ``job.json`` alone; docs/job-format.md documents the file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from ..errors import JobFormatError
from ..model.sheetmap import Region, SheetMap
from ..process.constants import Process
from ..process.ops import Op, Stage
from .schema import FORMAT, VERSION, check_job


@dataclass
class Job:
    """A compiled job: what to run, in which stages, on which sheets."""

    name: str
    sheet_maps: list[SheetMap]
    bodies: dict[str, list[str]]
    stages: list[Stage]
    ops: list[Op]
    process: Process = field(default_factory=Process)
    material: str = "default"
    machine: str = "default"
    provenance: dict[str, Any] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def __repr__(self) -> str:  # the dataclass default would print every region
        return (
            f"Job({self.name!r}, {len(self.sheet_maps)} sheets, {len(self.bodies)} bodies, "
            f"{len(self.ops)} ops, {len(self.stages)} stage{'s' if len(self.stages) != 1 else ''}, "
            f"material={self.material!r}, machine={self.machine!r})"
        )

    # -- the design -------------------------------------------------------------
    @property
    def thicknesses(self) -> list[float]:
        return [m.thickness for m in self.sheet_maps]

    @property
    def width(self) -> float:
        return self.sheet_maps[0].width

    @property
    def height(self) -> float:
        return self.sheet_maps[0].height

    def ops_in(self, stage: int) -> list[Op]:
        return [op for op in self.ops if op.stage == stage]

    def op(self, op_id: int) -> Op:
        for o in self.ops:
            if o.id == op_id:
                return o
        raise KeyError(op_id)

    # -- checking ---------------------------------------------------------------
    def simulate(self):
        """Run the process model over the ops; returns an Outcome (see stackcad.simulate)."""
        from ..simulate import simulate

        return simulate(self.sheet_maps, self.ops, self.stages, self.process)

    def verify(self):
        """What will come out of the machine: an Outcome with ``.ok``, pieces and problems.

        The simulation of the ops, and the settings: a pen whose energy per mm the machine
        cannot deliver within 2 % (``pens.energy_problems``) cuts another depth than planned.
        """
        import dataclasses

        from ..simulate import ENERGY, Problem
        from .pens import energy_problems

        outcome = self.simulate()
        off = [Problem(ENERGY, "error", (), None, None, message) for message in energy_problems(self)]
        off += self._weak_welds()
        return dataclasses.replace(outcome, problems=outcome.problems + off) if off else outcome

    def _weak_welds(self) -> list:
        """A strength asked with ``stack.weld(..., strength=)`` that the ops no longer give."""
        from ..simulate import WEAK, Problem
        from .report import fused_edges, weld_length_in

        per_mm = self.process.weld_strength_kpa * self.process.joint_width * 1e-3
        out = []
        fused = None
        for r in self.extras.get("weld_requests", []):
            if not r.get("asked_n") or "region" not in r:
                continue
            region = Polygon(r["region"])
            fused = fused_edges(self) if fused is None else fused  # once for every request
            delivered = weld_length_in(self, region, r["sheets"][0], fused) * per_mm
            if delivered < 0.99 * r["asked_n"]:
                p = region.representative_point()
                out.append(Problem(
                    WEAK, "error", (), r["sheets"][0], (p.x, p.y),
                    f"the weld between '{r['parts'][0]}' and '{r['parts'][1]}' (sheets {r['sheets'][0]}-"
                    f"{r['sheets'][1]}) gives {delivered:.0f} N, not the {r['asked_n']:g} N asked",
                ))
        return out

    def report(self, verify: bool = True) -> str:
        """Operations per kind, stages, joint strengths and warnings, as text."""
        from .report import report

        return report(self, self.verify() if verify else None)

    def joints(self):
        """Welded and healed lengths per body (see report.joints)."""
        from .report import joints

        return joints(self)

    # -- job.json ---------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "version": VERSION,
            "units": "mm",
            "name": self.name,
            "material": self.material,
            "machine": self.machine,
            "provenance": self.provenance,
            "process": self.process.to_dict(),
            "work_area": {"width": self.width, "height": self.height},
            "sheets": [
                {"index": m.index, "z": round(m.z, 6), "thickness": m.thickness}
                for m in self.sheet_maps
            ],
            "bodies": [{"name": b, "parts": parts} for b, parts in self.bodies.items()],
            "regions": [
                {
                    "sheet": m.index,
                    "label": r.label,
                    "exterior": _ring(r.polygon.exterior.coords),
                    "holes": [_ring(h.coords) for h in r.polygon.interiors],
                }
                for m in self.sheet_maps
                for r in m.regions
            ],
            "stages": [s.to_dict() for s in self.stages],
            "ops": [o.to_dict() for o in self.ops],
            **({"extras": self.extras} if self.extras else {}),
        }

    def to_json(self, path: str | Path | None = None) -> str:
        """The job as JSON text; also written to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=1, sort_keys=False) + "\n"
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_dict(cls, d: dict, source: str = "job.json", limits: dict | None = None) -> "Job":
        """A job from a parsed job.json document, checked first (``check_job``, within the
        input ``limits``): a JobFormatError names the key path (``ops[12].points[3]``) and what
        is wrong."""
        check_job(d, source, limits)
        wa = d["work_area"]
        regions: dict[int, list[Region]] = {}
        for r in d["regions"]:
            poly = Polygon(r["exterior"], r.get("holes", []))
            regions.setdefault(int(r["sheet"]), []).append(Region(r["label"], poly))
        maps, z = [], 0.0
        for s in d["sheets"]:
            maps.append(
                SheetMap(
                    index=int(s["index"]),
                    z=float(s.get("z", z)),
                    thickness=float(s["thickness"]),
                    width=float(wa["width"]),
                    height=float(wa["height"]),
                    regions=regions.get(int(s["index"]), []),
                )
            )
            z = maps[-1].z + maps[-1].thickness
        return cls(
            name=d.get("name", "job"),
            sheet_maps=maps,
            bodies={b["name"]: list(b["parts"]) for b in d["bodies"]},
            stages=[Stage.from_dict(s) for s in d["stages"]],
            ops=[Op.from_dict(o) for o in d["ops"]],
            process=Process.from_dict(d.get("process", {})),
            material=d.get("material", "default"),
            machine=d.get("machine", "default"),
            provenance=d.get("provenance", {}),
            extras=d.get("extras", {}),
        )

    @classmethod
    def from_json(cls, source: str | Path, limits: dict | None = None) -> "Job":
        """Read a job from JSON text or from a path to a ``job.json`` file.

        Args:
            source: the JSON text, or the file's path.
            limits: input limits raised for this file, e.g. ``{"ops": 200_000}``
                (``stackcad.process.limits``). Defaults to None: the limits in force.

        Raises:
            JobFormatError: the file cannot be read, is not JSON (a truncated file), is over
                an input limit (named, with how to raise it), or is not a job (the message
                names the file, the key path and what is wrong).
        """
        from ..process.limits import Limits

        limits = Limits(limits)
        text = str(source)
        name = "job.json"
        if not text.lstrip().startswith("{"):
            name = str(source)
            try:
                if Path(source).is_file():
                    limits.file(Path(source), JobFormatError)
                text = Path(source).read_text(encoding="utf-8")
            except FileNotFoundError:
                raise JobFormatError(f"job file {name} does not exist") from None
            except (OSError, UnicodeDecodeError) as e:
                why = e.strerror.lower() if isinstance(e, OSError) and e.strerror else str(e)
                raise JobFormatError(f"cannot read {name}: {why}") from None
        limits.check("file_mb", len(text) / 1e6, name, JobFormatError, f"{len(text) / 1e6:.1f} MB of JSON")
        try:
            d = json.loads(text, parse_int=_whole)
        except _LongNumber as e:
            raise JobFormatError(
                f"{name}: line {_line(text, text.find(e.digits))}: a whole number of {len(e.digits):,} digits: job.json "
                f"holds mm and counts, never that long: write it again with stackcad (job.to_json, or stackcad build -o)"
            ) from None
        except RecursionError:
            raise JobFormatError(
                f"{name}: line {_line(text, _too_deep(text, limits['depth']))}: arrays and objects nested more than "
                f"{limits['depth']:g} deep (the input limit depth): write it again with stackcad (job.to_json, or "
                f"stackcad build -o)"
            ) from None
        except json.JSONDecodeError as e:
            ends = not text.rstrip().endswith("}") or e.pos >= len(text.rstrip()) - 1
            cut = " (the file ends early: truncated?)" if ends else ""
            raise JobFormatError(
                f"{name}: not valid JSON at line {e.lineno}, column {e.colno}: {e.msg}{cut}: "
                f"write it again with stackcad (job.to_json, or stackcad build -o)"
            ) from None
        return cls.from_dict(d, name, limits)

    # -- laser files (stackcad.job.pens, stackcad.export) ----------------------------
    def pen_plan(self, machine=None, material=None) -> list:
        """The PenSets of every stage on ``machine`` (profile, name or path; default: the job's)."""
        from ..machine.profiles import as_machine, as_material
        from .pens import pen_plan

        return pen_plan(self, as_machine(machine, self.machine), as_material(material, self.material))

    def estimate(self, machine=None) -> float:
        """Estimated laser time in seconds over all stages and sets (``timing.run_time``, no bound)."""
        from ..machine.profiles import as_machine
        from .timing import run_time

        machine = as_machine(machine, self.machine)
        return sum(run_time(s, machine, bound=False).seconds for s in self.pen_plan(machine))

    def timing(self, machine=None):
        """The estimate per stage and in total, split up, with its lower bound (a
        ``stackcad.job.timing.JobTime``; ``machine`` defaults to the job's)."""
        from .timing import job_time

        return job_time(self, machine)

    def optimise(self, order: str = "auto") -> "Job":
        """Order the paths inside every pen for less travel and merge doubled cuts, in place
        (``stackcad.job.order``); ``extras`` then record what it saved and the time estimate.
        ``order``: "auto", "fast" or "thorough" (see ``Stack.compile``)."""
        from .order import optimise

        return optimise(self, order)

    def save(self, directory: str | Path, formats=None, name: str | None = None, **profiles) -> list[Path]:
        """Write the laser files, job.json, README.txt and the job sheet index.html into
        ``directory`` (see export.save)."""
        from ..export import save

        return save(self, directory, formats, name, **profiles)

    # -- pictures (stackcad.preview) ---------------------------------------------
    def _repr_svg_(self) -> str | None:
        """Jupyter shows a job as its picture: assembled, exploded, toolpaths per stage."""
        from ..preview import repr_svg

        return repr_svg(self)

    def _repr_html_(self) -> str | None:
        """Jupyter prefers this to ``_repr_svg_``: the job sheet's summary, the same picture
        over a table of the stages (stackcad.export.sheet); None (the picture) if it fails."""
        from ..export import summary_html

        return summary_html(self)

    def show(self, toolpaths: bool = True, **viewer) -> None:
        """Send the job to OCP CAD Viewer (``pip install "stackcad[viewer]"``): the sheets, and the
        toolpaths per stage and pen in the pens' colours; without a viewer, say how to get one.

        Args:
            toolpaths: send the toolpaths. Defaults to True.
            **viewer: ``port=`` and the options of ``ocp_vscode.show`` (see ``stackcad.preview.viewer``).
        """
        from ..preview import show

        show(self, toolpaths=toolpaths, **viewer)


class _LongNumber(ValueError):
    def __init__(self, digits: str) -> None:
        super().__init__(f"{len(digits)} digits")
        self.digits = digits


def _whole(digits: str) -> int:
    """A JSON integer; a long one refused before Python converts it (quadratic, and refused past 4,300 digits)."""
    if len(digits.lstrip("-")) > 30:
        raise _LongNumber(digits)
    return int(digits)


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, max(pos, 0)) + 1


def _too_deep(text: str, deepest: float) -> int:
    """Where JSON ``text`` first nests deeper than ``deepest`` (strings skipped), -1 if nowhere."""
    import re

    depth = 0
    for m in re.finditer(r'"(?:[^"\\]|\\.)*"|[\[\]{}]', text):
        c = m.group()
        if c in ("[", "{"):
            depth += 1
            if depth > deepest:
                return m.start()
        elif c in ("]", "}"):
            depth -= 1
    return -1


def _ring(coords) -> list[list[float]]:
    return [[round(x, 6), round(y, 6)] for x, y in list(coords)[:-1]]

