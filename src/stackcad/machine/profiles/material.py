"""Material profiles: what one kind of sheet needs from the laser.

A material profile holds the speed model (``[speed]``), the process numbers the planner
and simulator use (kerf, weld depth, release and heal offsets, strengths, limits) and
the remaining pen settings (power, PPI, air assist per operation, the defocused heal
pass). docs/profiles.md lists every key with its unit.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...process.constants import Process
from ..speed import SpeedModel
from ._reader import Table

#: Operation kinds that may set air assist (docs/process.md's four kinds).
AIR_KINDS: tuple[str, ...] = ("cut", "weld", "release", "heal")

#: ``[heal]`` figures that are assumptions until the heal calibration measures them.
_HEAL_FIGURES: tuple[str, ...] = ("max_gap", "keepout_below")


@dataclass(frozen=True)
class Heal:
    """The heal operation's settings: offset cut, then a defocused pass."""

    offset: float
    """Distance (mm) of the extra cut from the severed gap."""
    defocus: float
    """How far (mm) the focus moves away from the material for the defocused pass."""
    speed: float
    """Speed (mm/s) of the defocused pass."""
    power: float
    """Power (%) of the defocused pass."""
    strength_kpa: float
    """Shear strength of a heal over ``joint_width``."""
    keepout: float = 0.6
    """Closest (mm) a heal may come to another body in its sheet."""
    max_gap: float | None = None
    """Widest gap (mm) a heal bridges; None: one kerf (an assumption, docs/process.md)."""
    keepout_below: float | None = None
    """Closest (mm) a heal may come to a loose part's kerf in the sheets below; None: ``keepout``."""
    calibrated: tuple[str, ...] = ()
    """Which of ``max_gap`` and ``keepout_below`` the heal calibration measured."""


@dataclass(frozen=True)
class Material:
    """One material profile (see docs/profiles.md for the keys).

    Attributes:
        name: profile name, e.g. ``"acrylic-3mm"``.
        description: one line for people.
        thickness: nominal sheet thickness, mm.
        thickness_tolerance: how far a sheet may be from ``thickness`` (mm) and still be cut
            with this profile's speeds.
        speed: the speed model (``S_1``, ``a``, ``b``, measured weld speeds).
        kerf: width of material a cut removes, mm.
        allow_subkerf: accept features narrower than the kerf (gaps, holes, slivers) with a
            warning instead of refusing them at compile.
        power: laser power for cuts, welds and releases, percent (docs/process.md fixes 100).
        ppi: laser pulses per inch.
        air: air assist per operation kind.
        weld_depth: fraction of the lower sheet a weld cuts into.
        weld_strength_kpa: shear strength of a weld over ``joint_width``.
        release_offset: distance of a release cut from its parent's path, mm.
        heal: the heal settings.
        joint_width: width (mm) over which weld and heal strengths act.
        max_stack_height: tallest stack one stage may hold, mm.
        min_sheet_thickness: thinnest usable sheet, mm.
        calibrated: whether the numbers were measured on a machine.
        note: where the numbers come from.
        source: the file the profile was read from.
    """

    name: str
    description: str
    thickness: float
    speed: SpeedModel
    kerf: float
    power: float
    ppi: int
    air: dict[str, bool]
    weld_depth: float
    weld_strength_kpa: float
    release_offset: float
    heal: Heal
    joint_width: float
    max_stack_height: float
    min_sheet_thickness: float
    calibrated: bool
    note: str
    source: str
    thickness_tolerance: float = 0.3
    allow_subkerf: bool = False

    def fits(self, thickness: float) -> bool:
        """Whether a sheet ``thickness`` mm thick is cut with this profile's speeds."""
        return abs(thickness - self.thickness) <= self.thickness_tolerance + 1e-9

    @property
    def process(self) -> Process:
        """The process numbers of docs/process.md, filled from this profile."""
        return Process(
            kerf=self.kerf,
            release_offset=self.release_offset,
            heal_offset=self.heal.offset,
            heal_defocus=self.heal.defocus,
            heal_keepout=self.heal.keepout,
            heal_max_gap=self.heal.max_gap,
            heal_keepout_below=self.heal.keepout_below,
            calibrated=tuple(f"heal_{name}" for name in self.heal.calibrated),
            weld_depth=self.weld_depth,
            weld_strength_kpa=self.weld_strength_kpa,
            heal_strength_kpa=self.heal.strength_kpa,
            joint_width=self.joint_width,
            max_stack_height=self.max_stack_height,
            min_sheet_thickness=self.min_sheet_thickness,
        )

    @classmethod
    def from_table(cls, top: Table, name: str, source: str) -> "Material":
        """Read and check a parsed material file (errors name ``source`` and the key)."""
        thickness = top.number("thickness", above=0.0)
        speed_t, weld_t, release_t, heal_t, limits_t, air_t = (
            top.table(k, required=k == "speed") for k in ("speed", "weld", "release", "heal", "limits", "air")
        )
        try:
            speed = SpeedModel(
                s1=speed_t.number("s1", above=1.0),
                a=speed_t.number("a"),
                b=speed_t.number("b"),
                thickness=thickness,
                weld_speeds=speed_t.numbers("weld_speeds", [], above=0.0),
            )
        except ValueError as exc:
            raise speed_t.error("a", f"and 'b' do not make a falling speed curve: {exc}") from None
        heal = Heal(
            offset=heal_t.number("offset", 0.4, above=0.0),
            defocus=heal_t.number("defocus", 3.0, above=0.0),
            speed=heal_t.number("speed", above=0.0),
            power=heal_t.number("power", 100.0, above=0.0, maximum=100.0),
            strength_kpa=heal_t.number("strength_kpa", 784.0, above=0.0),
            keepout=heal_t.number("keepout", 0.6, above=0.0),
            max_gap=heal_t.number("max_gap", above=0.0) if heal_t.has("max_gap") else None,
            keepout_below=heal_t.number("keepout_below", above=0.0) if heal_t.has("keepout_below") else None,
            calibrated=heal_t.strings("calibrated", []),
        )
        for figure in heal.calibrated:
            if figure not in _HEAL_FIGURES or not heal_t.has(figure):
                raise heal_t.error(
                    "calibrated", f"lists {figure!r}: it may list {' and '.join(_HEAL_FIGURES)}, each only where "
                    f"this file also sets it (a calibrated figure is a measured value)"
                )
        material = cls(
            name=top.string("name", name),
            description=top.string("description", ""),
            thickness=thickness,
            speed=speed,
            kerf=top.number("kerf", minimum=0.0),
            power=top.number("power", 100.0, above=0.0, maximum=100.0),
            ppi=top.integer("ppi", 1000, minimum=1),
            air={kind: air_t.boolean(kind, False) for kind in AIR_KINDS},
            weld_depth=weld_t.number("depth", 0.3, above=0.0, maximum=1.0),
            weld_strength_kpa=weld_t.number("strength_kpa", 1470.0, above=0.0),
            release_offset=release_t.number("offset", 0.2, above=0.0),
            heal=heal,
            joint_width=limits_t.number("joint_width", 1.0, above=0.0),
            max_stack_height=limits_t.number("max_stack_height", 24.0, above=0.0),
            min_sheet_thickness=limits_t.number("min_sheet_thickness", 1.0, above=0.0),
            calibrated=top.boolean("calibrated"),
            note=top.string("note", ""),
            source=source,
            thickness_tolerance=top.number("thickness_tolerance", 0.3, above=0.0),
            allow_subkerf=top.boolean("allow_subkerf", False),
        )
        for table in (speed_t, weld_t, release_t, heal_t, limits_t, air_t, top):
            table.finish()
        return material
