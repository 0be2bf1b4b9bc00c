"""Operations and stages: what the laser is told to do, in execution order.

The kinds and their parameters are docs/process.md's table:

- ``cut``: severs sheets ``sheet .. top`` along the path; fuses interfaces ``sheet .. top-1``
  on both sides (interface ``i`` joins sheet ``i`` and ``i+1``).
- ``weld``: ``sheet >= 1`` is the upper sheet of the welded interface; severs
  ``sheet .. top`` and fuses interfaces ``sheet-1 .. top-1`` on both sides.
- ``release``: an extra cut ``release_offset`` to ``side`` of its ``parent``'s path through
  ``sheet .. top``; removes the parent's fusions on that side at interfaces
  ``sheet-1 .. top-1``; its own sever merges with the parent's kerf.
- ``heal``: closes the sever of sheet ``sheet`` (the top sheet of its stage) along
  ``points``: an extra cut ``heal_offset`` to ``side``, then a defocused pass along the gap.

``top`` is the highest sheet present in the op's stage. ``points`` are (x, y) in mm; a
closed path does not repeat its first point. ``side`` is "left" or "right" of the
direction of travel through ``points`` (for a closed counter-clockwise path, left is inside).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np
import shapely
from shapely.geometry import LineString

Kind = Literal["cut", "weld", "release", "heal"]
Side = Literal["left", "right"]
KINDS: tuple[str, ...] = ("cut", "weld", "release", "heal")


@dataclass
class Op:
    """One laser operation."""

    id: int
    stage: int
    kind: str
    sheet: int
    points: list[tuple[float, float]]
    closed: bool = False
    side: str | None = None
    parent: int | None = None
    note: str = ""
    declared_severs: tuple[int, ...] = ()
    """Sheets where the op severs body material on purpose: the paper's axle spiral cuts the
    sheets above the interface it welds. Verify lists such severs with their length, and only
    for an op whose path is a spiral (docs/process.md); every other sever through a body
    fails, declared or not."""

    @property
    def line(self) -> LineString:
        """The path as shapely geometry (a closed path returns to its start)."""
        if len(self.points) < 2:
            return LineString(list(self.points))
        pts = np.asarray(self.points, dtype=float)  # one array: the geometry made at once, not per vertex
        if self.closed and len(pts) >= 3:
            return shapely.linearrings(pts)
        return shapely.linestrings(pts)

    @property
    def length(self) -> float:
        return self.line.length

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "stage": self.stage,
            "kind": self.kind,
            "sheet": self.sheet,
            "side": self.side,
            "parent": self.parent,
            "closed": self.closed,
            "points": [[round(x, 6), round(y, 6)] for x, y in self.points],
            "note": self.note,
            **({"declared_severs": list(self.declared_severs)} if self.declared_severs else {}),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Op":
        return cls(
            id=int(d["id"]),
            stage=int(d["stage"]),
            kind=str(d["kind"]),
            sheet=int(d["sheet"]),
            points=[(float(x), float(y)) for x, y in d["points"]],
            closed=bool(d.get("closed", False)),
            side=d.get("side"),
            parent=d.get("parent"),
            note=d.get("note", ""),
            declared_severs=tuple(int(i) for i in d.get("declared_severs", ())),
        )


PER_PEN_Z = "per-pen Z"
"""The ``unless`` of a step a machine with per-pen Z does by itself (the table moves around
a heal's defocused pass: its pen carries the Z offset)."""
STEP_KINDS: tuple[str, ...] = ("remove", "lay", "focus", "lower table", "raise table")
"""What a manual step does (``step["do"]``), docs/process.md "Stages"."""


def rounded(coords) -> list[tuple[float, float]]:
    """``[(round(x, 6), round(y, 6)), ...]`` of an (n, 2) array, worked out in numpy: the
    nearest integer to x·10⁶ divided back by 10⁶ (a correctly rounded division: the double
    nearest that decimal, as Python's ``round`` of a float gives), and ``round`` itself
    wherever x·10⁶ comes within 10⁻⁶ of a half (there the product's own rounding may
    decide). The ops' points, where rounding them one by one took 2-3 % of a compile."""
    xy = np.asarray(coords, dtype=float).reshape(-1, 2)
    scaled = xy * 1e6
    points = (np.rint(scaled) / 1e6).tolist()
    unsure = (np.abs(scaled - np.floor(scaled) - 0.5) < 1e-6) | ~(np.abs(scaled) < 1e9)
    for i in np.flatnonzero(unsure.any(axis=1)).tolist():
        x, y = xy[i].tolist()  # Python floats: a numpy float rounds as numpy does
        points[i] = [round(x, 6), round(y, 6)]
    return [(x, y) for x, y in points]


@dataclass
class Stage:
    """One run of the laser over the sheets present.

    ``steps`` are the operator's manual steps before and during the stage, in order, as
    plain dicts (``{"do": kind, ...}``, ``STEP_KINDS``; docs/job-format.md); ``instructions``
    is their text (``steps_text``). ``remove`` lists the pieces the simulation lifts out at
    the break before the stage, ``focus`` the height (mm above the bed) of the top of the
    stack in it, and ``out`` (last stage only) the pieces that come out at the end.
    Stages made by hand or read from an older job.json may have none of these.
    """

    index: int
    sheets: list[int]
    instructions: str = ""
    reason: str = ""
    focus: float | None = None
    remove: list[dict] = field(default_factory=list)
    steps: list[dict] = field(default_factory=list)
    out: list[dict] = field(default_factory=list)

    @property
    def top(self) -> int:
        return max(self.sheets)

    def steps_for(self, per_pen_z: bool) -> list[dict]:
        """The steps on a machine with or without per-pen Z (it does the ``unless`` ones itself)."""
        return [s for s in self.steps if not (per_pen_z and s.get("unless") == PER_PEN_Z)]

    def to_dict(self) -> dict:
        out = {
            "index": self.index,
            "sheets": list(self.sheets),
            "instructions": self.instructions,
            "reason": self.reason,
        }
        if self.focus is not None:
            out["focus"] = round(self.focus, 6)
        if self.steps:
            out["remove"] = [dict(r) for r in self.remove]
            out["steps"] = [dict(s) for s in self.steps]
        if self.out:
            out["out"] = [dict(p) for p in self.out]
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Stage":
        return cls(
            index=int(d["index"]),
            sheets=[int(s) for s in d["sheets"]],
            instructions=d.get("instructions", ""),
            reason=d.get("reason", ""),
            focus=float(d["focus"]) if d.get("focus") is not None else None,
            remove=[dict(r) for r in d.get("remove", [])],
            steps=[dict(s) for s in d.get("steps", [])],
            out=[dict(p) for p in d.get("out", [])],
        )


# ----------------------------------------------------------------------------------------
# the operator's steps (docs/process.md, "Stages")


def stack_height(thickness: Sequence[float], sheets: Sequence[int]) -> float:
    """Height (mm above the bed) of the top of the stack of ``sheets``: their thicknesses summed."""
    return float(sum(thickness[i] for i in sheets))


def operator_steps(
    stage: Stage,
    previous_top: int,
    thickness: Sequence[float],
    remove: Sequence[dict] = (),
    heals: bool = False,
    defocus: float = 3.0,
) -> list[dict]:
    """The manual steps before and during ``stage``, in order: take out ``remove`` (the
    pieces lifted at the break before it), lay the sheets above ``previous_top``, focus on
    the top of the stack; with ``heals``, on machines without per-pen Z, lower the table by
    ``defocus`` before the defocused pass and raise it back (and focus again) after it."""
    height = round(stack_height(thickness, stage.sheets), 6)
    steps = [{"do": "remove", **dict(r)} for r in remove]
    for sheet in range(previous_top + 1, stage.top + 1):
        steps.append({"do": "lay", "sheet": sheet, "thickness": thickness[sheet], "on": "bed" if sheet == 0 else "top"})
    steps.append({"do": "focus", "height": height})
    if heals and defocus:
        d = round(defocus, 6)
        lower = {"do": "lower table", "mm": d, "height": round(height + d, 6), "before": "heal defocus"}
        steps.append({**lower, "unless": PER_PEN_Z})
        steps.append({"do": "raise table", "mm": d, "height": height, "after": "heal defocus", "unless": PER_PEN_Z})
    return steps


def stage_steps(
    stages: Sequence[Stage],
    stage: Stage,
    thickness: Sequence[float],
    heals: bool = False,
    defocus: float = 3.0,
    per_pen_z: bool | None = None,
) -> list[dict]:
    """The manual steps of ``stage`` (one of ``stages``) on a machine with (``per_pen_z``) or
    without per-pen Z (None: all, the table moves marked ``unless``). A stage without steps
    (made by hand, or read from an older job.json) gets the ones its sheets and ``heals``
    imply: lay, focus, the table moves; its removals were not recorded."""
    steps = list(stage.steps)
    if not steps:
        k = list(stages).index(stage) if stage in stages else 0
        previous = stages[k - 1].top if k else -1
        steps = operator_steps(stage, previous, thickness, (), heals, defocus)
    if per_pen_z is None:
        return steps
    return Stage(stage.index, stage.sheets, steps=steps).steps_for(per_pen_z)


def fill_stage(stage: Stage, steps: list[dict], remove: Sequence[dict] = ()) -> Stage:
    """Give ``stage`` its steps, removals and focus, and the instructions written from them."""
    stage.remove = [dict(r) for r in remove]
    stage.steps = steps
    stage.focus = next((s["height"] for s in steps if s["do"] == "focus"), stage.focus)
    stage.instructions = steps_text(steps, stage.reason)
    return stage


def steps_text(steps: Sequence[dict], reason: str = "", conditional: bool = True) -> str:
    """The steps as sentences, in order (``step_sentences``), then why the stage exists.
    ``conditional``: say which steps a machine with per-pen Z leaves out."""
    out = step_sentences(steps, conditional)
    if reason:
        out.append(f"(Why a new stage: {reason}.)")
    return " ".join(out)


def step_sentences(steps: Sequence[dict], conditional: bool = True) -> list[str]:
    """One sentence per step, consecutive sheets laid in one."""
    out: list[str] = []
    k = 0
    while k < len(steps):
        run = 1
        if steps[k]["do"] == "lay":
            while k + run < len(steps) and steps[k + run]["do"] == "lay" and steps[k + run]["on"] == "top":
                run += 1
            out.append(lay_text(steps[k : k + run]))
        else:
            out.append(step_text(steps[k], conditional))
        k += run
    return out


def step_text(step: dict, conditional: bool = True) -> str:
    """One step as a sentence."""
    do = step["do"]
    if do == "remove":
        return removal_text(step) + "."
    if do == "lay":
        return lay_text([step])
    if do == "focus":
        return f"Focus the laser on the top of the stack, {_mm(step['height'])} above the bed."
    if_no_z = "If the machine has no per-pen Z: " if conditional and step.get("unless") == PER_PEN_Z else ""
    if do == "lower table":
        text = (
            f"Lower the table by {_mm(step['mm'])} before the {step.get('before', 'heal defocus')} pass "
            f"(focus {_mm(step['mm'])} above the stack, {_mm(step['height'])} above the bed)."
        )
    elif do == "raise table":
        text = (
            f"Raise the table by {_mm(step['mm'])} after the {step.get('after', 'heal defocus')} pass and "
            f"focus again on the top of the stack, {_mm(step['height'])} above the bed."
        )
    else:
        text = f"{do.capitalize()}: " + ", ".join(f"{k} {v}" for k, v in step.items() if k != "do") + "."
    return if_no_z + (text[0].lower() + text[1:] if if_no_z else text)


def removal_text(piece: dict) -> str:
    """``Remove the surplus in sheet 1 at (97.5, 55.0) (770 mm^2)``, and why, without a full stop."""
    return "Remove " + piece_text(piece)


def piece_text(piece: dict) -> str:
    """``the surplus in sheet 1 at (97.5, 55.0) (770 mm^2)`` (or the bodies it holds), and why
    it forces a stage break where it does."""
    what = "the surplus" if not piece.get("bodies") else " + ".join(f"body '{b}'" for b in piece["bodies"])
    x, y = piece["point"]
    text = f"{what} in {sheets_text(piece['sheets'])} at ({x:.1f}, {y:.1f}) ({piece['area']:.0f} mm^2)"
    if piece.get("forces_break"):
        text += ": " + (piece.get("why") or "it would be trapped") + "; it must come out at this break"
    return text


def lay_text(steps: Sequence[dict]) -> str:
    """Laying consecutive sheets, as one sentence, each sheet's thickness named bottom first."""
    what = sheets_text([s["sheet"] for s in steps])
    size = thickness_text({s["sheet"]: s["thickness"] for s in steps})
    order = ", bottom first," if len(steps) > 1 else ","
    if steps[0]["on"] == "bed":
        return f"Lay {what} ({size}) on the bed{order} aligned to the origin corner."
    return f"Lay {what} ({size}) on top{order} aligned with the sheets below."


def thickness_text(thickness: Mapping[int, float] | Sequence[float]) -> str:
    """Each sheet's thickness, bottom first, runs of one thickness together: ``"3 mm"`` (one
    sheet), ``"3 mm each"`` (all alike), ``"sheet 0: 5 mm, sheets 1-3: 3 mm"``. ``thickness``
    maps sheet to mm, or lists them from sheet 0: the operator must not lay the wrong one."""
    by_sheet = dict(thickness) if isinstance(thickness, Mapping) else dict(enumerate(thickness))
    sheets = sorted(by_sheet)
    if len(set(by_sheet.values())) == 1:
        return _mm(by_sheet[sheets[0]]) + (" each" if len(sheets) > 1 else "")
    runs: list[list[int]] = []
    for sheet in sheets:
        if runs and runs[-1][-1] == sheet - 1 and by_sheet[runs[-1][-1]] == by_sheet[sheet]:
            runs[-1].append(sheet)
        else:
            runs.append([sheet])
    return ", ".join(f"{sheets_text(run)}: {_mm(by_sheet[run[0]])}" for run in runs)


def sheets_text(sheets: Sequence[int]) -> str:
    """"sheet 2", "sheets 0-3", "sheets 0, 2"."""
    sheets = sorted(sheets)
    if len(sheets) == 1:
        return f"sheet {sheets[0]}"
    if sheets == list(range(sheets[0], sheets[-1] + 1)):
        return f"sheets {sheets[0]}-{sheets[-1]}"
    return "sheets " + ", ".join(map(str, sheets))


def _mm(value: float) -> str:
    return f"{value:g} mm"
