"""The process constants of PROCESS.md, in the one place material profiles fill."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields


@dataclass(frozen=True)
class Process:
    """What the laser does to acrylic, as numbers (mm, kPa).

    Defaults are the paper's values (PROCESS.md, "Limits and strengths"); a material
    profile replaces them.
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

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "Process":
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


DEFAULT_PROCESS = Process()
