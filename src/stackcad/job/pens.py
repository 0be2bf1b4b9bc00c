"""Settings: a job's operations become laser pens, in run order, in sets a machine can hold.

Each distinct setting of a stage (operation kind, sheets cut through, defocus) becomes
one :class:`Pen` with power, speed (from the material's speed model), PPI, Z offset and
air assist, carrying its toolpaths. The depth of an operation in a stage whose top
sheet is ``t`` (docs/process.md):

- ``cut`` at ``k``: through sheets ``k..t``;
- ``weld`` at ``k``: through ``k..t`` and ``weld_depth`` (30 %) of ``k-1``;
- ``release`` at ``m``: through ``m..t``; its points are the path the laser cuts;
- ``heal`` of top sheet ``t``: two passes, a cut through ``t`` alone offset
  ``heal_offset`` to the op's side of its points (the gap), then a defocused pass along
  the gap with the focus ``heal_defocus`` away from the material (Z offset negative).

Process numbers (weld depth, heal offset and defocus) come from ``job.process``, the
numbers the job was planned with; laser settings (speeds, power, PPI, air) come from the
material profile.

Run order. Pens run one after another, so the ops of one pen run together. The order of
pens keeps ``job.ops`` (the planner's execution order) wherever docs/process.md allows and
enforces its rules where a plain grouping could break them: cuts and welds deepest first,
every release after its parent, heal cuts after everything else and defocused passes
last. Within a pen, toolpaths keep job order (inner contours before outer ones).

Sets. A stage needing more pens than the machine offers is split into consecutive sets of
files, run in order without moving the stack. A machine without per-pen Z also starts a
new set where the Z offset changes, with a manual step ("lower the table by 3 mm").

Speed overrides. ``job.extras["speed_overrides"]`` (``SPEED_OVERRIDES``) may map op ids
(as strings, since it travels in job.json) to a speed in mm/s that replaces the speed
model for that op's passes (a heal's defocused pass keeps the heal speed). An overridden
op gets a pen of its own speed, labelled with it, so ops of one kind and depth can run at
several speeds: the calibration pattern's speed ladder (stackcad.calibration) uses it.

Delivered settings. A pen's ``speed``, ``power`` and ``passes`` are what the machine will
run, on its own steps (:func:`deliver`); every writer writes them as they are. Depth
follows the energy per mm, power / speed (docs/process.md), so where no speed step is within
``ENERGY_TOLERANCE`` of the model's, power is lowered in proportion at the next slower
step (or passes are added, where the machine profile allows). ``required_speed`` and
``required_power`` keep what the model asked; :func:`energy_problems` names every pen still
off.
"""

from __future__ import annotations

import graphlib
import heapq
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from shapely.geometry import LinearRing, LineString

from ..errors import PlanError, ProfileError
from ..process.ops import KINDS, Op, Stage

if TYPE_CHECKING:
    from ..machine.profiles import Machine, Material
    from .job import Job

Point2 = tuple[float, float]

#: Pass kinds, in the order docs/process.md runs them when nothing else decides.
PASS_KINDS: tuple[str, ...] = ("cut", "weld", "release", "heal-cut", "heal-defocus")
_PARENTS = ("cut", "weld")
_HEALS = ("heal-cut", "heal-defocus")
ENERGY_TOLERANCE = 0.02
"""How far a pen's delivered energy per mm may be from the model's (relative)."""
SPEED_OVERRIDES = "speed_overrides"
"""``job.extras`` key: ``{"<op id>": mm/s}``, speeds that replace the model for those ops."""


@dataclass(frozen=True)
class Toolpath:
    """One path the laser follows, from op ``op`` of the job."""

    op: int
    points: tuple[Point2, ...]
    closed: bool

    @property
    def length(self) -> float:
        """Length in mm, including the closing segment of a closed path."""
        pts = self.points + (self.points[:1] if self.closed else ())
        return sum(math.dist(p, q) for p, q in zip(pts, pts[1:]))


@dataclass(frozen=True)
class Pen:
    """One laser setting of a pen set and the toolpaths that use it, in run order.

    Attributes:
        index: slot in its set (0-based): the colour, layer or pen number.
        color: ``#RRGGBB`` of the slot on the machine.
        kind: one of ``PASS_KINDS``.
        label: what the pen does, e.g. ``"weld sheet 1 to 0 (through 1-2)"``.
        sheets: sheets cut through, lowest first.
        depth: material the pass goes through, mm (a weld's partial sheet included).
        power: percent, as the machine sets it (see ``energy_ratio``).
        speed: mm/s, as the machine runs it (on its speed steps, where it has them).
        ppi: laser pulses per inch.
        z_offset: mm; negative moves the focus away from the material (table lowered).
        air: air assist on.
        passes: how many times each toolpath is run.
        paths: the toolpaths, in run order.
        required_speed: mm/s the speed model (or an override) asks for.
        required_power: percent the material profile asks for.
    """

    index: int
    color: str
    kind: str
    label: str
    sheets: tuple[int, ...]
    depth: float
    power: float
    speed: float
    ppi: int
    z_offset: float
    air: bool
    passes: int
    paths: tuple[Toolpath, ...]
    required_speed: float
    required_power: float

    @property
    def name(self) -> str:
        """``"P<index> <label>"``: the layer name writers use."""
        return f"P{self.index} {self.label}"

    @property
    def energy_ratio(self) -> float:
        """Delivered energy per mm over the model's: (passes x power / speed) / (power / speed asked)."""
        return self.passes * self.power / self.speed / (self.required_power / self.required_speed)


@dataclass(frozen=True)
class PenSet:
    """The pens of one file set: run after the previous set, without moving the stack.

    Attributes:
        stage: the stage it belongs to.
        stage_number: 1-based position of the stage in the job (file names use it).
        number: 1-based position of the set within its stage.
        pens: the pens, slot 0 first, in run order.
        table_offset: Z offset (mm) to set by hand for the whole set, on machines
            without per-pen Z; 0 otherwise.
        before: manual steps before the set runs.
        after: manual steps after it (e.g. raising the table back).
    """

    stage: Stage
    stage_number: int
    number: int
    pens: tuple[Pen, ...]
    table_offset: float
    before: tuple[str, ...]
    after: tuple[str, ...]

    @property
    def runs(self) -> list[tuple[Pen, Toolpath]]:
        """Every run of a toolpath in execution order, with its pen."""
        return [(pen, path) for pen in self.pens for _ in range(pen.passes) for path in pen.paths]


@dataclass(frozen=True)
class _Setting:
    """The identity of a pen within a stage: what it does to which sheets."""

    kind: str
    sheets: tuple[int, ...]
    into: int | None  # the sheet a weld cuts partly into
    z_offset: float
    speed: float | None = None  # an override (mm/s) instead of the speed model


def pen_plan(job: "Job", machine: "Machine", material: "Material") -> list[PenSet]:
    """The pen sets of every stage of ``job`` on ``machine``, in run order.

    Raises:
        PlanError: an op names a sheet or parent that its stage does not have.
        ProfileError: a pen needs a speed above the machine's ``max_speed``.
    """
    thickness = {m.index: m.thickness for m in job.sheet_maps}
    overrides = speed_overrides(job)
    sets: list[PenSet] = []
    for number, stage in enumerate(job.stages, start=1):
        ops = job.ops_in(stage.index)
        passes = [p for op in ops for p in _passes(op, stage, job, overrides.get(op.id))]
        if not passes:
            continue
        order = _run_order(passes, ops, thickness, job.process.weld_depth)
        chunks = _chunks(order, machine)
        z_before = 0.0
        for n, chunk in enumerate(chunks, start=1):
            pens = tuple(
                _pen(setting, slot, tuple(path for s, path in passes if s == setting), thickness, job, material, machine)
                for slot, setting in enumerate(chunk)
            )
            z = 0.0 if machine.per_pen_z else chunk[0].z_offset
            before = [f"Do not move the stack: run set {n} right after set {n - 1}."] if n > 1 else []
            after = _table_steps(-z) if n == len(chunks) else []
            sets.append(PenSet(stage, number, n, pens, z, tuple(before + _table_steps(z - z_before)), tuple(after)))
            z_before = z
    return sets


def speed_overrides(job: "Job") -> dict[int, float]:
    """``job.extras["speed_overrides"]`` as op id -> mm/s, checked against the job's ops.

    Raises:
        PlanError: not a table of op ids to positive speeds, or an id the job lacks.
    """
    raw = job.extras.get(SPEED_OVERRIDES)
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise PlanError(f"job.extras[{SPEED_OVERRIDES!r}] must map op ids to speeds in mm/s, got {raw!r}")
    ids = {op.id for op in job.ops}
    out: dict[int, float] = {}
    for key, speed in raw.items():
        try:
            op_id = int(key)
        except (TypeError, ValueError):
            raise PlanError(f"speed override key {key!r} is not an op id") from None
        if op_id not in ids:
            raise PlanError(f"speed override for op {op_id}, which the job does not have")
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) or speed <= 0:
            raise PlanError(f"speed override for op {op_id} must be a positive speed in mm/s, got {speed!r}")
        out[op_id] = float(speed)
    return out


def _passes(op: Op, stage: Stage, job: "Job", speed: float | None = None) -> list[tuple[_Setting, Toolpath]]:
    """The setting and toolpath(s) of one op; a heal gives an offset cut and a defocused pass.

    ``speed`` overrides the speed model for every pass but a heal's defocused one.
    """
    if op.kind not in KINDS:
        raise PlanError(f"op {op.id}: unknown kind {op.kind!r} (kinds: {', '.join(KINDS)})")
    top = stage.top
    sheets = tuple(range(op.sheet, top + 1))
    missing = [s for s in sheets if s not in stage.sheets]
    if op.sheet not in stage.sheets or missing:
        raise PlanError(
            f"op {op.id} ({op.kind} at sheet {op.sheet}) reaches sheets that stage {stage.index + 1} does not hold "
            f"(it holds {stage.sheets})"
        )
    path = Toolpath(op.id, tuple(op.points), op.closed)
    if op.kind == "weld":
        if op.sheet - 1 not in stage.sheets:
            raise PlanError(f"op {op.id}: a weld at sheet {op.sheet} needs sheet {op.sheet - 1} below it in stage {stage.index + 1}")
        return [(_Setting("weld", sheets, op.sheet - 1, 0.0, speed), path)]
    if op.kind != "heal":
        return [(_Setting(op.kind, sheets, None, 0.0, speed), path)]
    if op.sheet != top:
        raise PlanError(f"op {op.id}: a heal of sheet {op.sheet} must be in a stage whose top sheet it is (top is {top})")
    if op.side not in ("left", "right"):
        raise PlanError(f"op {op.id}: a heal needs a side, 'left' or 'right', got {op.side!r}")
    distance = job.process.heal_offset if op.side == "left" else -job.process.heal_offset
    cuts = [
        (_Setting("heal-cut", (top,), None, 0.0, speed), Toolpath(op.id, pts, closed)) for pts, closed in _offset(path, distance)
    ]
    return cuts + [(_Setting("heal-defocus", (top,), None, -job.process.heal_defocus), path)]


def _offset(path: Toolpath, distance: float) -> list[tuple[tuple[Point2, ...], bool]]:
    """``path`` moved ``distance`` to its left (negative: right), kept parallel with mitred corners."""
    line = LinearRing(path.points) if path.closed else LineString(path.points)
    out = line.offset_curve(distance, join_style="mitre", mitre_limit=5.0)
    parts = list(getattr(out, "geoms", [out]))
    result = []
    for part in parts:
        pts = [tuple(map(float, p)) for p in part.coords]
        closed = len(pts) > 3 and pts[0] == pts[-1]
        result.append((tuple(pts[:-1] if closed else pts), closed))
    return result


def _run_order(
    passes: list[tuple[_Setting, Toolpath]], ops: list[Op], thickness: dict[int, float], weld_depth: float
) -> list[_Setting]:
    """Settings in run order: job order where docs/process.md's rules allow, the rules where not."""
    first: dict[_Setting, int] = {}
    for setting, _ in passes:
        first.setdefault(setting, len(first))
    by_op = {path.op: setting for setting, path in passes}
    graph: graphlib.TopologicalSorter[_Setting] = graphlib.TopologicalSorter()
    for s in first:
        graph.add(s)
    parents = [s for s in first if s.kind in _PARENTS]
    depth = {s: _depth(s, thickness, weld_depth) for s in parents}
    for deep in parents:
        for shallow in parents:
            if depth[deep] > depth[shallow] + 1e-9:
                graph.add(shallow, deep)
    for op in ops:
        if op.kind == "release" and op.parent in by_op:
            graph.add(by_op[op.id], by_op[op.parent])
    others = [s for s in first if s.kind not in _HEALS]
    for s in first:
        if s.kind == "heal-cut":
            graph.add(s, *others)
        elif s.kind == "heal-defocus":
            graph.add(s, *others, *(h for h in first if h.kind == "heal-cut"))
    graph.prepare()
    # Kahn's algorithm, always taking the ready setting that appears first in the job.
    index, ready, order = list(first), [], []
    while graph.is_active():
        for s in graph.get_ready():
            heapq.heappush(ready, first[s])
        chosen = index[heapq.heappop(ready)]
        order.append(chosen)
        graph.done(chosen)
    return order


def _depth(s: _Setting, thickness: dict[int, float], weld_depth: float) -> float:
    """Material a setting goes through, mm."""
    partial = weld_depth * thickness[s.into] if s.into is not None else 0.0
    return sum(thickness[i] for i in s.sheets) + partial


def _pen(
    s: _Setting,
    slot: int,
    paths: tuple[Toolpath, ...],
    thickness: dict[int, float],
    job: "Job",
    material: "Material",
    machine: "Machine",
) -> Pen:
    """The pen of one setting in pen slot ``slot``: speed from the speed model, the rest from the material."""
    top_first = [thickness[i] for i in reversed(s.sheets)]
    lo, hi = s.sheets[0], s.sheets[-1]
    span = f"sheet {lo}" if lo == hi else f"sheets {lo}-{hi}"
    power = material.power
    if s.kind == "weld":
        speed = material.speed.weld(top_first, thickness[s.into], job.process.weld_depth)
        label = f"weld sheet {lo} to {s.into} (through {span})"
    elif s.kind == "heal-defocus":
        speed, power = material.heal.speed, material.heal.power
        label = f"heal defocus {span} (focus {-s.z_offset:g} mm away)"
    else:
        speed = material.speed.cut(top_first)
        label = f"{s.kind.replace('-', ' ')} {span}"
    if s.speed is not None:
        speed = s.speed
        label += f" at {s.speed:.2f}".rstrip("0").rstrip(".") + " mm/s"
    if speed > machine.max_speed:
        raise ProfileError(
            f"pen '{label}' needs {speed:.1f} mm/s but machine {machine.name} moves at most "
            f"{machine.max_speed:g} mm/s: lower the speed in material {material.name} or raise max_speed"
        )
    run_speed, run_power, passes = deliver(speed, power, machine)
    return Pen(
        index=slot,
        color=machine.colors[slot],
        kind=s.kind,
        label=label,
        sheets=s.sheets,
        depth=0.0 if s.kind == "heal-defocus" else _depth(s, thickness, job.process.weld_depth),
        power=run_power,
        speed=run_speed,
        ppi=material.ppi,
        z_offset=s.z_offset,
        air=material.air["heal" if s.kind in _HEALS else s.kind],
        passes=passes,
        paths=paths,
        required_speed=speed,
        required_power=power,
    )


def deliver(speed: float, power: float, machine: "Machine", max_passes: int | None = None) -> tuple[float, float, int]:
    """The (speed, power, passes) ``machine`` runs for a pen the model wants at ``speed`` mm/s and ``power`` %.

    Speed and power land on the machine's own steps. The nearest speed step keeps the power
    if that holds the energy per mm (passes x power / speed) within ``ENERGY_TOLERANCE``;
    else the next slower step with the power lowered in proportion, else the next faster
    one with it raised; then the same with 2..``max_passes`` passes (default: the
    profile's), each at that many times the speed. If none holds, the closest of them.
    """
    limit = machine.max_passes if max_passes is None else max_passes
    want = power / speed
    best: tuple[float, float, int] | None = None
    best_off = math.inf
    for passes in range(1, limit + 1):
        per_pass = passes * speed  # n passes at n times the speed: the same energy per mm
        if passes > 1 and per_pass > machine.max_speed:
            break
        slower, faster = _speed_steps(per_pass, machine)
        nearest = min((slower, faster), key=lambda v: abs(math.log(v / per_pass)))
        for v, p in ((nearest, power), (slower, power * slower / per_pass), (faster, power * faster / per_pass)):
            p = _power_step(p, machine)
            off = abs(passes * p / v / want - 1)
            if off <= ENERGY_TOLERANCE:
                return v, p, passes
            if off < best_off:
                best, best_off = (v, p, passes), off
    assert best is not None
    return best


def _speed_steps(speed: float, machine: "Machine") -> tuple[float, float]:
    """The machine's speed steps at or just below and at or just above ``speed`` (mm/s).

    Percent controllers (ULS) step by 0.1 % of ``max_speed``, G-code's F by 0.1 mm/min
    (nearest only: far inside ``ENERGY_TOLERANCE``); mm/s (LightBurn) is taken as asked.
    """
    if machine.speed_unit == "mm/min":
        k = min(round(speed * 600.0), math.floor(machine.max_speed * 600.0 + 1e-9))
        return k / 600.0, k / 600.0
    if machine.speed_unit != "percent":
        return speed, speed
    x = speed / machine.max_speed * 1000.0
    lo, hi = (min(max(1, k), 1000) for k in (math.floor(x + 1e-9), math.ceil(x - 1e-9)))
    return lo / 1000.0 * machine.max_speed, hi / 1000.0 * machine.max_speed  # as export.units.effective_speed


def _power_step(power: float, machine: "Machine") -> float:
    """``power`` (%) on the machine's power steps (G-code S levels, else 0.1 %), within min_power..100."""
    levels = machine.gcode.s_max if machine.gcode is not None else 1000
    lowest = max(1, math.ceil(machine.min_power * levels / 100.0 - 1e-9))
    return min(max(round(power * levels / 100.0), lowest), levels) * 100.0 / levels


def energy_problems(
    job: "Job", machine: "Machine | str | None" = None, material: "Material | str | None" = None
) -> list[str]:
    """One message per pen of ``job`` whose delivered energy per mm is more than
    ``ENERGY_TOLERANCE`` off the model's, saying what to change; empty when all are within.

    ``machine`` and ``material`` (profiles, names or paths) default to the job's.
    """
    from ..machine.profiles import as_machine, as_material

    machine = as_machine(machine, job.machine)
    sets = pen_plan(job, machine, as_material(material, job.material))
    return [message for s in sets for message in set_energy_problems(s, machine)]


def set_energy_problems(pen_set: PenSet, machine: "Machine") -> list[str]:
    """``energy_problems`` of one pen set."""
    off = [pen for pen in pen_set.pens if abs(pen.energy_ratio - 1) > ENERGY_TOLERANCE]
    return [_energy_message(pen_set, pen, machine) for pen in off]


def _energy_message(pen_set: PenSet, pen: Pen, machine: "Machine") -> str:
    ops = list(dict.fromkeys(t.op for t in pen.paths))
    op_list = f"op{'s' if len(ops) > 1 else ''} {', '.join(map(str, ops))}"
    where = f"stage {pen_set.stage_number} set {pen_set.number} pen {pen.name} ({op_list})"
    setting = f"{pen.speed:.3g} mm/s"
    if machine.speed_unit == "percent":
        setting += f" ({round(pen.speed / machine.max_speed * 1000) / 10:.1f} % of {machine.max_speed:g} mm/s)"
    ratio = pen.energy_ratio
    effect = "it may not cut as deep as planned" if ratio < 1 else "it cuts deeper than planned"
    fixes = []
    v, p, n = deliver(pen.required_speed, pen.required_power, machine, max_passes=16)
    if n > machine.max_passes and abs(n * p / v / (pen.required_power / pen.required_speed) - 1) <= ENERGY_TOLERANCE:
        fixes.append(f"allow {n} passes ([pens] max_passes = {n} in machine profile {machine.name})")
    if machine.min_power > 0:
        fixes.append(f"lower min_power ({machine.min_power:g} %) if the laser fires reliably below it")
    if machine.speed_unit == "percent":
        fixes.append(
            f"if max_speed ({machine.max_speed:g} mm/s) was not measured, time a long line at 100 % speed and set it "
            "(the 0.1 % steps move with it)"
        )
        fixes.append("use a machine profile whose software takes speed in mm/s or mm/min")
    else:
        fixes.append("use a machine profile that can set this speed and power")
    return (
        f"{where}: it needs {pen.required_speed:.3g} mm/s at {pen.required_power:g} % power; "
        f"{machine.name} can run at best {setting} at {pen.power:g} % power, "
        f"{pen.passes} pass{'es' if pen.passes > 1 else ''}: "
        f"{ratio:.3f} x the energy per mm (allowed {1 - ENERGY_TOLERANCE:g}..{1 + ENERGY_TOLERANCE:g}), so {effect}. "
        f"To fix: {'; or '.join(fixes)}."
    )


def _chunks(order: list[_Setting], machine: "Machine") -> list[list[_Setting]]:
    """Consecutive runs of at most ``machine.pens`` settings; without per-pen Z, one Z per run."""
    chunks: list[list[_Setting]] = []
    for setting in order:
        current = chunks[-1] if chunks else None
        z_changes = current is not None and not machine.per_pen_z and setting.z_offset != current[0].z_offset
        if current is None or len(current) == machine.pens or z_changes:
            chunks.append([setting])
        else:
            current.append(setting)
    return chunks


def _table_steps(dz: float) -> list[str]:
    """The manual step that moves the focus by ``dz`` mm (negative: away from the material)."""
    if abs(dz) < 1e-9:
        return []
    if dz < 0:
        return [f"Lower the table by {-dz:g} mm (focus {-dz:g} mm above the stack) before this set."]
    return [f"Raise the table by {dz:g} mm (focus back on the top of the stack)."]
