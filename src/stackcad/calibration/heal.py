"""The heal calibration: the two heal figures docs/process.md marks as assumptions, measured.

- **Gap row** (sheet 1, stage 2's top): the paper's heal specimen (its Figure 17, a 25 mm
  square cut from a sheet and healed on every side) three times, with gaps of 1, 1.5 and 2
  kerfs: the square's cut, then (for the wider ones) a second cut beside it, outside, whose
  kerf merges with the first, then the heal inside the square. A square that stays in its
  sheet when pushed by hand was bridged: ``heal_max_gap`` is the widest gap that held, with
  every narrower one holding too.
- **Keep-out row**: a loose tab is cut in sheet 0 (stage 1); sheet 1 goes on (stage 2) and a
  healed square's edge runs 1.0, 0.8, 0.6, 0.4 and 0.2 mm from the tab's cut (centre to
  centre). A tab that still lifts out after the job was not welded by the defocused heat:
  ``heal_keepout_below`` is the nearest distance whose tab stayed free, with every farther
  one free too.

``heal_calibration()`` builds the job; ``.save(folder)`` writes it with HEAL-CALIBRATION.txt
and the measurement file to fill in; :func:`heal_profile` reads the filled-in file and writes
the material profile with the measured figures and ``calibrated = [...]``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

from .data import CalibrationError, MeasurementError

if TYPE_CHECKING:
    from ..job.job import Job
    from ..machine.profiles import Machine, Material

INSTRUCTIONS = "HEAL-CALIBRATION.txt"
MEASUREMENTS = "heal.measurements.csv"
GAPS = (1.0, 1.5, 2.0)
"""Gaps of the gap row, in kerfs."""
DISTANCES = (1.0, 0.8, 0.6, 0.4, 0.2)
"""Distances (mm) of the keep-out row's heals from the tab's kerf below."""
SQUARE = 25.0
WIDTH, HEIGHT = 170.0, 90.0
RESULTS = {"gap": ("held", "open"), "keepout": ("free", "stuck")}


@dataclass
class HealCalibration:
    """The heal calibration job (two sheets of one material, two stages)."""

    job: "Job"
    machine: "Machine"
    material: "Material"

    def outputs(self, formats: Iterable[str] | None = None, name: str | None = None) -> dict[str, bytes]:
        """Every file of the folder, in memory: the job's, the instructions, the measurement file."""
        from ..export import files, outputs

        stem = files.safe_name(name or self.job.name)
        out = outputs(self.job, self.machine, self.material, formats, stem)
        out[INSTRUCTIONS] = instructions(self).encode("utf-8")
        out[MEASUREMENTS] = measurement_template(self.material.kerf).encode("utf-8")
        return out

    def save(self, directory: str | Path, formats: Iterable[str] | None = None, name: str | None = None,
             *, force: bool = False) -> list[Path]:
        from ..export import files

        stem = files.safe_name(name or self.job.name)
        return files.commit(Path(directory), self.outputs(formats, stem), stem, force=force, stack=self.job.name)


def heal_calibration(material: "Material | str | Path | None" = None, machine: "Machine | str | Path | None" = None,
                     name: str = "heal-calibration") -> HealCalibration:
    """The heal calibration job for ``material`` on ``machine``."""
    from shapely.geometry import box

    from ..job import Job
    from ..machine.profiles import as_machine, as_material
    from ..model.sheetmap import Region, SheetMap
    from ..process.ops import Op, Stage, rounded

    machine, material = as_machine(machine), as_material(material)
    kerf, t = material.kerf, material.thickness
    ops: list[Op] = []

    def add(stage, kind, sheet, pts, closed=True, side=None, note=""):
        ops.append(Op(len(ops), stage, kind, sheet, rounded(pts), closed, side,
                      None, note))

    def square(x, y, grow=0.0):  # counter-clockwise: left is inside
        return [(x - grow, y - grow), (x + SQUARE + grow, y - grow), (x + SQUARE + grow, y + SQUARE + grow),
                (x - grow, y + SQUARE + grow)]

    # keep-out row: loose tabs in sheet 0, cut in stage 0
    # (20 x 15 mm, 5 mm inside the square above it on three sides: only its right edge is near)
    tabs = [(10.0 + 32.0 * k, 15.0) for k in range(len(DISTANCES))]
    for (x, y), d in zip(tabs, DISTANCES):
        add(0, "cut", 0, [(x, y), (x + 20, y), (x + 20, y + 15), (x, y + 15)], note=f"tab for {d:g} mm")
    # gap row and keep-out row in sheet 1, stage 1
    for k, g in enumerate(GAPS):
        x, y = 10.0 + 40.0 * k, 55.0
        add(1, "cut", 1, square(x, y), note=f"gap {g:g} kerf: the square")
        if g > 1:
            add(1, "cut", 1, square(x, y, (g - 1) * kerf), note=f"gap {g:g} kerf: widens it")
        add(1, "heal", 1, square(x, y), side="left", note=f"gap {g:g} kerf: the heal")
    for (x, y), d in zip(tabs, DISTANCES):
        # the square's right edge (the healed cut) runs d from the tab's cut below, centre to
        # centre: the distance docs/process.md's keep-out rule measures
        sx, sy = x + 20 + d - SQUARE, y - 5
        add(1, "cut", 1, square(sx, sy), note=f"keep-out {d:g} mm: the square")
        add(1, "heal", 1, square(sx, sy), side="left", note=f"keep-out {d:g} mm: the heal")
    sheets = [SheetMap(i, i * t, t, WIDTH, HEIGHT, [Region(None, box(0, 0, WIDTH, HEIGHT))]) for i in (0, 1)]
    stages = [Stage(0, [0], focus=t), Stage(1, [0, 1], "Lay the second sheet on top, aligned with the first.",
                                           focus=2 * t)]
    job = Job(name, sheets, {}, stages, ops, material.process, material=material.name, machine=machine.name,
              provenance={"stackcad": "heal calibration"})
    return HealCalibration(job, machine, material)


def instructions(cal: HealCalibration) -> str:
    k = cal.material.kerf
    gaps = ", ".join(f"{g:g} kerf ({g * k:.2f} mm)" for g in GAPS)
    return "\n".join([
        f"Heal calibration for {cal.material.name} on {cal.machine.name}",
        "",
        "Measures the two heal figures that are assumptions until measured (docs/process.md):",
        "heal_max_gap (the widest gap a heal bridges) and heal_keepout_below (how near a heal's",
        "defocused pass may come to a loose part's kerf in the sheet below).",
        f"Two sheets of {cal.material.name}, at least {WIDTH:g} x {HEIGHT:g} mm. Run the files as README.txt says:",
        "stage 1 cuts five tabs in the first sheet; leave them in, lay the second sheet on top, run stage 2.",
        "",
        f"1. Gap row (back, left to right): three {SQUARE:g} mm squares healed across gaps of {gaps}.",
        "   Push each square with a thumb: it stays in its sheet ('held') or falls out ('open').",
        "2. Keep-out row (front, left to right): squares whose right edge is healed " + ", ".join(f"{d:g}" for d in DISTANCES),
        "   mm from the cut of the tab under it (centre to centre). Lift the top sheet off, then try to lift",
        "   each tab out of the bottom sheet:"
        "   it moves ('free') or is welded in place ('stuck').",
        "",
        f"Write each result in {MEASUREMENTS} (test, value_mm, result), then:",
        f"   stackcad calibrate heal --results {MEASUREMENTS} --material {cal.material.name} -o my-acrylic.toml",
        "",
    ])


def measurement_template(kerf: float) -> str:
    rows = ["test,value_mm,result,notes"]
    rows += [f"gap,{g * kerf:.3f},," for g in GAPS]
    rows += [f"keepout,{d:g},," for d in DISTANCES]
    return "\n".join(rows) + "\n"


@dataclass(frozen=True)
class HealFit:
    """What the heal calibration measured: None where its row shows no safe value."""

    max_gap: float | None
    keepout_below: float | None


def read_results(text: str, source: str = "<data>") -> HealFit:
    """The figures a filled-in measurement file gives (rows with no result are skipped).

    Raises:
        MeasurementError: an unknown test or result, a value that is not a positive number.
    """
    seen: dict[str, list[tuple[float, str]]] = {"gap": [], "keepout": []}
    reader = csv.DictReader(io.StringIO(text))
    missing = {"test", "value_mm", "result"} - set(reader.fieldnames or ())
    if missing:
        raise MeasurementError(f"the header needs the columns test, value_mm, result (missing: {', '.join(sorted(missing))})", source, 1)
    for n, row in enumerate(reader, start=2):
        test, result = (row.get("test") or "").strip(), (row.get("result") or "").strip().lower()
        if not result:
            continue
        if test not in RESULTS or result not in RESULTS[test]:
            raise MeasurementError(
                f"test {test!r} with result {result!r}: write gap with held or open, keepout with free or stuck", source, n
            )
        try:
            value = float(row["value_mm"])
        except (TypeError, ValueError):
            value = float("nan")
        if not value > 0:
            raise MeasurementError(f"value_mm {row.get('value_mm')!r} must be a positive number of mm", source, n)
        seen[test].append((value, result))
    # the widest gap held with every narrower one held; the nearest tab free with every farther one free
    gaps = sorted(seen["gap"])
    max_gap = None
    for value, result in gaps:
        if result != "held":
            break
        max_gap = value
    keep = None
    for value, result in sorted(seen["keepout"], reverse=True):
        if result != "free":
            break
        keep = value
    return HealFit(max_gap, keep)


def heal_profile(results: str | Path, material: "Material | str | Path | None" = None) -> str:
    """The material profile's text with the measured heal figures (``[heal] max_gap``,
    ``keepout_below``, ``calibrated``).

    Raises:
        CalibrationError: the results settle neither figure.
    """
    from ..machine.profiles import as_material
    from .machine_check import _set

    path = Path(results)
    fit = read_results(path.read_text(encoding="utf-8"), str(path))
    material = as_material(material)
    text = _material_text(material)
    measured = []
    if fit.max_gap is not None:
        text = _set(text, "max_gap", f"{fit.max_gap:g}", "heal", comment="mm, measured: stackcad calibrate heal")
        measured.append("max_gap")
    if fit.keepout_below is not None:
        text = _set(text, "keepout_below", f"{fit.keepout_below:g}", "heal", comment="mm, measured: stackcad calibrate heal")
        measured.append("keepout_below")
    if not measured:
        raise CalibrationError(
            f"{path}: no gap held and no tab stayed free (or no result is filled in): nothing to write; "
            f"check the focus and the heal pass's speed, and run the calibration again"
        )
    listed = ", ".join(f'"{m}"' for m in measured)
    return _set(text, "calibrated", f"[{listed}]", "heal")


def _material_text(material: "Material") -> str:
    from importlib import resources

    source = Path(material.source)
    if source.is_file():
        return source.read_text(encoding="utf-8")
    shipped = resources.files("stackcad.machine.profiles") / "materials" / f"{material.name}.toml"
    if not shipped.is_file():
        raise CalibrationError(f"material profile {material.name!r} is not a file stackcad can copy")
    return shipped.read_text(encoding="utf-8")
