"""job.json checked before it is read: every key of docs/job.schema.json, and what the
schema cannot say (sheets, stages, bodies and op ids referred to exist, sheets present in
an op's stage). Each error is a JobFormatError naming the file, the key path
(``ops[12].points[3]``) and what is wrong. Keys a reader does not know are allowed (files
of version 1 grow optional keys); numbers must be finite everywhere."""

from __future__ import annotations

import math
from dataclasses import fields

from ..errors import JobFormatError, fmt_num
from ..process.constants import ASSUMED, Process
from ..process.limits import Limits, fmt_count, how
from ..process.ops import KINDS

FORMAT = "stackcad.job"
VERSION = 1


_LIMIT_MM = 1e6
"""Largest process number a job may hold (coordinates: the ``coordinate_mm`` input limit)."""


class _Reader:
    """Checks one job.json document, key by key; each error names the key path."""

    def __init__(self, source: str, far: float = _LIMIT_MM) -> None:
        self.source = source
        self.far = far

    def fail(self, path: str, problem: str) -> JobFormatError:
        return JobFormatError(f"{self.source}: {path or 'the file'} {problem}")

    def obj(self, v, path: str, required: tuple[str, ...] = ()) -> dict:
        if not isinstance(v, dict):
            raise self.fail(path, f"must be an object, got {_kind(v)}")
        for key in required:
            if key not in v:
                raise self.fail(_at(path, key), "is missing")
        return v

    def arr(self, v, path: str, least: int = 0) -> list:
        if not isinstance(v, list):
            raise self.fail(path, f"must be an array, got {_kind(v)}")
        if len(v) < least:
            raise self.fail(path, f"must hold at least {least} item{'s' if least != 1 else ''}, got {len(v)}")
        return v

    def string(self, v, path: str, choices: tuple | None = None, null: bool = False) -> str | None:
        if v is None and null:
            return None
        if not isinstance(v, str):
            raise self.fail(path, f"must be a string{' or null' if null else ''}, got {_kind(v)}")
        if choices is not None and v not in choices:
            raise self.fail(path, f"must be one of {', '.join(map(repr, choices))}, got {v!r}")
        return v

    def num(self, v, path: str, low: float | None = None, high: float | None = None,
            above: float | None = None) -> float:
        """``v`` as a float: a finite number within [low, high] (default: +-``coordinate_mm``)."""
        low = -self.far if low is None else low
        high = self.far if high is None else high
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.fail(path, f"must be a number, got {_kind(v)}")
        if not math.isfinite(v):
            raise self.fail(path, f"must be a finite number, got {v}")
        if (above is not None and not v > above) or v < low or v > high:
            low_text = f"above {above:g}" if above is not None else f"at least {low:g}"
            raise self.fail(path, f"must be a number {low_text} and at most {high:g}, got {fmt_num(v)}")
        return float(v)

    def int_(self, v, path: str, among=None, what: str = "") -> int:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v != int(v):
            raise self.fail(path, f"must be a whole number, got {_kind(v)}")
        if among is not None and int(v) not in among:
            known = sorted(among)
            if not known:
                span = f"there is no {what}"
            elif len(known) == 1:
                span = f"there is {what} {known[0]} only"
            elif known[-1] - known[0] + 1 == len(known):
                span = f"there are {what}s {known[0]}..{known[-1]}"
            else:
                span = f"there are {what}s " + ", ".join(map(str, known[:10])) + (", ..." if len(known) > 10 else "")
            raise self.fail(path, f"is {int(v)}, but there is no {what} {int(v)} ({span})")
        return int(v)

    def point(self, v, path: str) -> None:
        self.arr(v, path)
        if len(v) != 2:
            raise self.fail(path, f"must be an [x, y] point, got {len(v)} numbers")
        self.num(v[0], path + "[0]")
        self.num(v[1], path + "[1]")

    def points(self, v, path: str, least: int) -> None:
        for i, p in enumerate(self.arr(v, path, least)):
            self.point(p, f"{path}[{i}]")

    def finite_everywhere(self, v, path: str) -> None:
        """Free-form data (provenance, extras): any numbers in it are finite."""
        if isinstance(v, float) and not math.isfinite(v):
            raise self.fail(path, f"must be a finite number, got {v}")
        if isinstance(v, dict):
            for k, x in v.items():
                self.finite_everywhere(x, _at(path, str(k)))
        elif isinstance(v, list):
            for i, x in enumerate(v):
                self.finite_everywhere(x, f"{path}[{i}]")


def check_job(d, source: str = "job.json", limits: dict | Limits | None = None) -> None:
    """Raise JobFormatError, naming the key path and what is wrong, unless ``d`` is a job.json
    document this stackcad reads (docs/job.schema.json, docs/job-format.md) within the input
    limits (``ops``, ``vertices``, ``depth`` of provenance and extras, ``coordinate_mm``)."""
    limits = limits if isinstance(limits, Limits) else Limits(limits)
    r = _Reader(source, limits["coordinate_mm"])
    r.obj(d, "")
    _check_size(d, source, limits)
    if d.get("format") != FORMAT:
        raise JobFormatError(f"{source}: not a stackcad job: format is {d.get('format')!r}, expected {FORMAT!r}")
    version = r.int_(d.get("version", 1), "version")
    if version > VERSION:
        raise JobFormatError(
            f"{source}: job.json version {version} is newer than this stackcad reads ({VERSION}): upgrade stackcad"
        )
    if version < 1:
        raise r.fail("version", f"must be 1, got {version}")
    r.obj(d, "", ("work_area", "sheets", "bodies", "regions", "stages", "ops"))
    if "units" in d:
        r.string(d["units"], "units", ("mm",))
    for key in ("name", "material", "machine"):
        if key in d:
            r.string(d[key], key)
    for key in ("provenance", "extras"):
        if key in d:
            r.finite_everywhere(r.obj(d[key], key), key)
    process = r.obj(d.get("process", {}), "process")
    for k, name in enumerate(r.arr(process.get("calibrated", []), "process.calibrated")):
        r.string(name, f"process.calibrated[{k}]", tuple(ASSUMED))
    for f in fields(Process):
        if f.name in process and f.name != "calibrated":
            high = 1.0 if f.name == "weld_depth" else 1e6
            low, above = (0.0, None) if f.name == "kerf" else (-_LIMIT_MM, 0.0)
            r.num(process[f.name], f"process.{f.name}", low=low, high=high, above=above)
    wa = r.obj(d["work_area"], "work_area", ("width", "height"))
    for key in ("width", "height"):
        r.num(wa[key], f"work_area.{key}", above=0.0, high=1e4)
    sheets = r.arr(d["sheets"], "sheets", 1)
    for i, s in enumerate(sheets):
        p = f"sheets[{i}]"
        r.obj(s, p, ("index", "thickness"))
        if r.int_(s["index"], p + ".index") != i:
            raise r.fail(p + ".index", f"is {s['index']}: sheets are listed bottom first, numbered 0, 1, 2..., so it must be {i}")
        r.num(s["thickness"], p + ".thickness", above=0.0, high=1e3)
        if "z" in s:
            r.num(s["z"], p + ".z", low=0.0)
    sheet_ids = set(range(len(sheets)))
    names: set[str] = set()
    for i, b in enumerate(r.arr(d["bodies"], "bodies")):
        p = f"bodies[{i}]"
        r.obj(b, p, ("name", "parts"))
        if r.string(b["name"], p + ".name") in names:
            raise r.fail(p + ".name", f"{b['name']!r} names a body twice: give each body its own name")
        names.add(b["name"])
        for k, part in enumerate(r.arr(b["parts"], p + ".parts", 1)):
            r.string(part, f"{p}.parts[{k}]")
    for i, reg in enumerate(r.arr(d["regions"], "regions")):
        p = f"regions[{i}]"
        r.obj(reg, p, ("sheet", "label", "exterior"))
        r.int_(reg["sheet"], p + ".sheet", sheet_ids, "sheet")
        label = r.string(reg["label"], p + ".label", null=True)
        if label is not None and label not in names:
            raise r.fail(p + ".label", f"is {label!r}, which is no body of the job (bodies: {', '.join(sorted(names))})")
        r.points(reg["exterior"], p + ".exterior", 3)
        for k, hole in enumerate(r.arr(reg.get("holes", []), p + ".holes")):
            r.points(hole, f"{p}.holes[{k}]", 3)
    stage_sheets: dict[int, set[int]] = {}
    for i, st in enumerate(r.arr(d["stages"], "stages", 1)):
        p = f"stages[{i}]"
        r.obj(st, p, ("index", "sheets"))
        index = r.int_(st["index"], p + ".index")
        if index != i:
            raise r.fail(p + ".index", f"is {index}: stages are listed in run order, numbered 0, 1, 2..., so it must be {i}")
        present = [r.int_(s, f"{p}.sheets[{k}]", sheet_ids, "sheet") for k, s in enumerate(r.arr(st["sheets"], p + ".sheets", 1))]
        if present != list(range(len(present))):
            raise r.fail(p + ".sheets", f"must be the sheets 0..top in order, got {present}")
        if i and len(present) < len(stage_sheets[i - 1]):
            raise r.fail(p + ".sheets", f"hold fewer sheets than stages[{i - 1}]: a stage adds sheets on top, never takes any away")
        stage_sheets[index] = set(present)
        for key in ("instructions", "reason"):
            if key in st:
                r.string(st[key], f"{p}.{key}")
        if st.get("focus") is not None:
            r.num(st["focus"], p + ".focus", low=0.0)
        for key in ("remove", "out"):
            for k, piece in enumerate(r.arr(st.get(key, []), f"{p}.{key}")):
                _check_piece(r, piece, f"{p}.{key}[{k}]", sheet_ids)
        for k, step in enumerate(r.arr(st.get("steps", []), p + ".steps")):
            _check_step(r, step, f"{p}.steps[{k}]", sheet_ids)
    ops = r.arr(d["ops"], "ops")
    ids = set()
    for i, op in enumerate(ops):
        p = f"ops[{i}]"
        r.obj(op, p, ("id", "stage", "kind", "sheet", "points"))
        op_id = r.int_(op["id"], p + ".id")
        if op_id in ids:
            raise r.fail(p + ".id", f"is {op_id} twice: every op has its own id")
        ids.add(op_id)
    for i, op in enumerate(ops):
        p = f"ops[{i}]"
        stage = r.int_(op["stage"], p + ".stage", set(stage_sheets), "stage")
        kind = r.string(op["kind"], p + ".kind", KINDS)
        sheet = r.int_(op["sheet"], p + ".sheet", sheet_ids, "sheet")
        if sheet not in stage_sheets[stage]:
            raise r.fail(p + ".sheet", f"is {sheet}, but stages[{stage}] holds sheets 0..{max(stage_sheets[stage])} only")
        if kind == "weld" and sheet < 1:
            raise r.fail(p + ".sheet", "is 0, but a weld names the upper sheet of the interface it welds (1 or more)")
        r.string(op.get("side"), p + ".side", ("left", "right"), null=True)
        if op.get("parent") is not None:
            r.int_(op["parent"], p + ".parent", ids, "op")
        if "closed" in op and not isinstance(op["closed"], bool):
            raise r.fail(p + ".closed", f"must be true or false, got {_kind(op['closed'])}")
        if "note" in op:
            r.string(op["note"], p + ".note")
        r.points(op["points"], p + ".points", 2)
        for k, s in enumerate(r.arr(op.get("declared_severs", []), p + ".declared_severs")):
            r.int_(s, f"{p}.declared_severs[{k}]", sheet_ids, "sheet")


def _check_size(d: dict, source: str, limits: Limits) -> None:
    """The counts the input limits bound, before any op or point is checked one by one."""

    def listed(v) -> list:
        return v if isinstance(v, list) else []

    ops = listed(d.get("ops"))
    limits.check("ops", len(ops), source, JobFormatError, f"{fmt_count(len(ops))} ops")
    points = sum(len(listed(op.get("points"))) for op in ops if isinstance(op, dict))
    for reg in listed(d.get("regions")):
        if isinstance(reg, dict):
            points += len(listed(reg.get("exterior"))) + sum(len(listed(h)) for h in listed(reg.get("holes")))
    limits.check("vertices", points, source, JobFormatError, f"{fmt_count(points)} points (ops and regions)")
    for key in ("provenance", "extras"):  # free-form: checked by walking it, so its depth is bounded first
        walk, deepest = [(d.get(key), 1)], limits["depth"]
        while walk:
            v, depth = walk.pop()
            if depth > deepest:
                raise JobFormatError(
                    f"{source}: {key} is nested more than {fmt_count(deepest)} levels deep, over the input limit "
                    f"depth: write the job again with stackcad (job.to_json, or stackcad build -o), or "
                    + how("depth", _depth(d.get(key)))
                )
            if isinstance(v, dict):
                walk.extend((x, depth + 1) for x in v.values())
            elif isinstance(v, list):
                walk.extend((x, depth + 1) for x in v)


def _depth(v) -> int:
    """Levels of nesting of ``v`` (an array or object counts one), without recursion."""
    walk, deepest = [(v, 1)], 0
    while walk:
        x, depth = walk.pop()
        if isinstance(x, (dict, list)):
            deepest = max(deepest, depth)
            walk.extend((y, depth + 1) for y in (x.values() if isinstance(x, dict) else x))
    return deepest


def _check_piece(r: _Reader, piece, path: str, sheet_ids: set[int]) -> None:
    r.obj(piece, path, ("sheets", "point", "area"))
    for k, s in enumerate(r.arr(piece["sheets"], path + ".sheets", 1)):
        r.int_(s, f"{path}.sheets[{k}]", sheet_ids, "sheet")
    r.point(piece["point"], path + ".point")
    r.num(piece["area"], path + ".area", low=0.0, high=1e12)
    for k, b in enumerate(r.arr(piece.get("bodies", []), path + ".bodies")):
        r.string(b, f"{path}.bodies[{k}]")


def _check_step(r: _Reader, step, path: str, sheet_ids: set[int]) -> None:
    do = r.string(r.obj(step, path, ("do",))["do"], path + ".do")
    if do == "lay":
        r.obj(step, path, ("sheet", "thickness", "on"))
        r.int_(step["sheet"], path + ".sheet", sheet_ids, "sheet")
        r.num(step["thickness"], path + ".thickness", above=0.0)
        r.string(step["on"], path + ".on", ("bed", "top"))
    elif do == "focus":
        r.num(r.obj(step, path, ("height",))["height"], path + ".height", low=0.0)
    elif do in ("lower table", "raise table"):
        r.obj(step, path, ("mm", "height"))
        r.num(step["mm"], path + ".mm", above=0.0)
        r.num(step["height"], path + ".height", low=0.0)
    elif do == "remove":
        _check_piece(r, step, path, sheet_ids)


def _at(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _kind(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f"the string {v!r}" if len(v) < 40 else "a string"
    if isinstance(v, (int, float)):
        return f"{v:g}" if isinstance(v, float) else str(v)
    return {"list": "an array", "dict": "an object"}.get(type(v).__name__, type(v).__name__)
