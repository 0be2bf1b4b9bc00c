"""Writing a material profile back to TOML, in the layout of the shipped files.

tomllib only reads, and a profile holds nothing but strings, numbers, booleans and arrays
of numbers, so the writer is a few lines of formatting rather than a dependency. Every
key :meth:`Material.from_table` reads is written, so the file stands on its own: loading
it gives back an equal :class:`Material` (its ``source`` aside). Used by the calibration
fit (``stackcad calibrate fit``) to write a fitted profile.
"""

from __future__ import annotations

import json
import math
from typing import Iterable

from ...errors import ProfileError
from .material import AIR_KINDS, Material

__all__ = ["material_toml"]


def material_toml(material: Material, header: Iterable[str] = ()) -> str:
    """``material`` as the text of a TOML profile that ``load_material`` reads back.

    Args:
        material: the profile to write.
        header: comment lines for the top of the file (without ``#``).

    Raises:
        ProfileError: a number that TOML cannot hold (NaN or infinity).
    """
    sp, heal = material.speed, material.heal
    lines = [_comment(line) for line in header]
    lines += [
        _kv("name", _str(material.name)),
        _kv("description", _str(material.description)),
        _kv("thickness", _num(material.thickness), "mm, nominal"),
        _kv("thickness_tolerance", _num(material.thickness_tolerance), "mm a sheet may differ from it"),
        _kv("calibrated", _bool(material.calibrated)),
        _kv("note", _str(material.note)),
        _kv("kerf", _num(material.kerf), "mm of material a cut removes"),
        _kv("allow_subkerf", _bool(material.allow_subkerf), "true: features narrower than the kerf only warn"),
        _kv("power", _num(material.power), "%"),
        _kv("ppi", str(int(material.ppi)), "laser pulses per inch"),
        "",
        _kv("[speed]", "", "S_(n+1) = S_n ** (a*t + b); mm/s, t in mm"),
        _kv("s1", _num(sp.s1), "mm/s that cut one sheet"),
        _kv("a", _num(sp.a), "per mm of the next sheet's thickness"),
        _kv("b", _num(sp.b)),
        _kv("weld_speeds", f"[{', '.join(_num(v) for v in sp.weld_speeds)}]", "measured mm/s through 1, 2, ... sheets"),
        "",
        "[weld]",
        _kv("depth", _num(material.weld_depth), "fraction of the lower sheet a weld cuts into"),
        _kv("strength_kpa", _num(material.weld_strength_kpa)),
        "",
        "[release]",
        _kv("offset", _num(material.release_offset), "mm"),
        "",
        "[heal]",
        _kv("offset", _num(heal.offset), "mm"),
        _kv("defocus", _num(heal.defocus), "mm"),
        _kv("speed", _num(heal.speed), "mm/s of the defocused pass"),
        _kv("power", _num(heal.power), "%"),
        _kv("strength_kpa", _num(heal.strength_kpa)),
        _kv("keepout", _num(heal.keepout), "mm: closest a heal comes to another body in its sheet"),
        "",
        "[limits]",
        _kv("max_stack_height", _num(material.max_stack_height), "mm"),
        _kv("min_sheet_thickness", _num(material.min_sheet_thickness), "mm"),
        _kv("joint_width", _num(material.joint_width), "mm"),
        "",
        "[air]",
        *(_kv(kind, _bool(material.air[kind])) for kind in AIR_KINDS),
    ]
    return "\n".join(lines) + "\n"


def _kv(key: str, value: str, comment: str = "") -> str:
    """``key = value``, with ``comment`` aligned after it (a table header when ``value`` is empty)."""
    text = key if not value else f"{key} = {value}"
    return f"{text.ljust(27)} # {comment}" if comment else text


def _comment(text: str) -> str:
    return "#" if not text else "# " + text.replace("\n", " ")


def _str(text: str) -> str:
    # A JSON string is a valid TOML basic string (same escapes: \" \\ \n \t \uXXXX).
    return json.dumps(text, ensure_ascii=False)


def _bool(value: bool) -> str:
    return "true" if value else "false"


def _num(value: float) -> str:
    """The shortest text that reads back as the same float (``repr``), always with a point."""
    value = float(value)
    if not math.isfinite(value):
        raise ProfileError(f"cannot write {value!r} into a TOML profile: every number must be finite")
    text = repr(value)
    return text if any(c in text for c in ".en") else text + ".0"
