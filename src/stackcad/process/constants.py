"""The process constants of docs/process.md, in the one place material profiles fill."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields


@dataclass(frozen=True)
class Process:
    """What the laser does to acrylic, as numbers (mm, kPa).

    Defaults are the paper's values (docs/process.md, "Limits and strengths"); a material
    profile replaces them. ``heal_max_gap`` and ``heal_keepout_below`` are assumptions, not
    measurements, until a calibration sets them (``calibrated`` names those it set).
    """

    kerf: float = 0.2
    """Width of material a cut removes; cut paths on part/surplus boundaries move half of it into the surplus."""
    release_offset: float = 0.2
    """Distance of a release cut from its parent's path."""
    heal_offset: float = 0.4
    """Distance of a heal's extra cut from the severed gap."""
    heal_defocus: float = 3.0
    """How far the table is lowered for the defocused heal pass."""
    heal_keepout: float = 0.6
    """Closest a heal may come to another body in its sheet (the heal offset plus a kerf):
    nearer, the defocused heat could weld a loose part to it."""
    heal_max_gap: float | None = None
    """Widest gap (mm) a heal's sliver is known to bridge. None: one kerf, the gap of one cut,
    which is all the paper's heal (its Figure 6) shows; ``stackcad calibrate heal`` measures it.
    A release beside the healed cut doubles the gap."""
    heal_keepout_below: float | None = None
    """Closest (mm) a heal's defocused pass may come to a loose part's kerf in the sheets below
    (the spot heats through its own sheet). None: ``heal_keepout``, an assumption until the
    heal calibration's keep-out row measures it."""
    calibrated: tuple[str, ...] = ()
    """The figures above that a calibration measured; the others are assumptions."""
    weld_depth: float = 0.3
    """Fraction of the lower sheet a weld cuts into."""
    weld_strength_kpa: float = 1470.0
    """Shear strength of a weld over a 1 mm wide path."""
    heal_strength_kpa: float = 784.0
    """Shear strength of a heal over a 1 mm wide path."""
    joint_width: float = 1.0
    """Width over which weld and heal strengths act."""
    max_stack_height: float = 24.0
    """Tallest stack one stage can weld without bubbles."""
    min_sheet_thickness: float = 1.0
    """Thinner sheets bend along welds."""

    def __post_init__(self) -> None:
        # the defaults follow the figures they derive from (a profile's own kerf and keep-out)
        if self.heal_max_gap is None:
            object.__setattr__(self, "heal_max_gap", self.kerf)
        if self.heal_keepout_below is None:
            object.__setattr__(self, "heal_keepout_below", self.heal_keepout)
        object.__setattr__(self, "calibrated", tuple(self.calibrated))

    def assumptions(self) -> list[tuple[str, float, str]]:
        """(figure, value, what settles it) for each assumed figure that no calibration measured."""
        return [(name, getattr(self, name), how) for name, how in ASSUMED.items() if name not in self.calibrated]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["calibrated"] = list(self.calibrated)
        return d

    @classmethod
    def from_dict(cls, data: dict) -> "Process":
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


ASSUMED = {
    "heal_max_gap": "the heal-gap row of `stackcad calibrate heal` (gaps of 1, 1.5 and 2 kerfs)",
    "heal_keepout_below": "the keep-out row of `stackcad calibrate heal` (heals over a loose tab in the sheet below)",
}
"""Process figures that are assumptions until a calibration measures them, and that calibration."""


DEFAULT_PROCESS = Process()
