"""Material and machine profiles: TOML files shipped with stackcad, or the user's own.

Shipped profiles live in ``materials/*.toml`` and ``machines/*.toml`` beside this module
and are found by name (``load_material("acrylic-3mm")``); any other TOML file is loaded
by path (``load_material("my-acrylic.toml")``). ``"default"`` names the default profile.
Every shipped number is an uncalibrated starting point (``calibrated = false``); each file
says where its numbers come from, and docs/profiles.md lists the keys and units.
"""

from __future__ import annotations

import functools

import tomllib
from importlib import resources
from pathlib import Path
from typing import Callable, TypeVar

from ...errors import ProfileError
from ._reader import Table
from .machine import FORMATS, GcodeDialect, LasDialect, Machine
from .material import Heal, Material

__all__ = [
    "DEFAULT_MACHINE",
    "DEFAULT_MATERIAL",
    "FORMATS",
    "GcodeDialect",
    "Heal",
    "LasDialect",
    "Machine",
    "Material",
    "material_for",
    "as_machine",
    "as_material",
    "load_machine",
    "load_material",
    "machines",
    "materials",
]

DEFAULT_MATERIAL = "acrylic-3mm"
DEFAULT_MACHINE = "uls-vls3.50"

P = TypeVar("P", Material, Machine)


def materials() -> list[str]:
    """Names of the shipped material profiles."""
    return _names("materials")


def machines() -> list[str]:
    """Names of the shipped machine profiles."""
    return _names("machines")


def load_material(name_or_path: str | Path = DEFAULT_MATERIAL) -> Material:
    """A material profile by shipped name, ``"default"``, or path to a TOML file.

    Raises:
        ProfileError: unknown name (the message lists the shipped ones) or a malformed
            file (the message names the file and the key).
    """
    return _load("materials", name_or_path, DEFAULT_MATERIAL, Material.from_table)


def material_for(thickness: float) -> Material:
    """The shipped material profile for sheets ``thickness`` mm thick (the nearest nominal
    thickness within its tolerance).

    Raises:
        ProfileError: no shipped profile is for that thickness (the message lists them).
    """
    shipped = [load_material(name) for name in materials()]
    fitting = [m for m in shipped if m.fits(thickness)]
    if not fitting:
        listed = ", ".join(f"{m.name} ({m.thickness:g} +- {m.thickness_tolerance:g} mm)" for m in shipped)
        raise ProfileError(
            f"no shipped material profile is for {thickness:g} mm sheets (shipped: {listed}): give "
            f"material= a profile of your own for that thickness (docs/profiles.md, docs/calibration.md)"
        )
    return min(fitting, key=lambda m: (abs(m.thickness - thickness), m.name))


def load_machine(name_or_path: str | Path = DEFAULT_MACHINE) -> Machine:
    """A machine profile by shipped name, ``"default"``, or path to a TOML file.

    Raises:
        ProfileError: unknown name (the message lists the shipped ones) or a malformed
            file (the message names the file and the key).
    """
    return _load("machines", name_or_path, DEFAULT_MACHINE, Machine.from_table)


def as_material(profile: Material | str | Path | None, default: str = DEFAULT_MATERIAL) -> Material:
    """``profile`` itself, or loaded by name or path (``default`` when None)."""
    return profile if isinstance(profile, Material) else load_material(profile or default)


def as_machine(profile: Machine | str | Path | None, default: str = DEFAULT_MACHINE) -> Machine:
    """``profile`` itself, or loaded by name or path (``default`` when None)."""
    return profile if isinstance(profile, Machine) else load_machine(profile or default)


def _names(kind: str) -> list[str]:
    folder = resources.files(__name__) / kind
    return sorted(f.name[: -len(".toml")] for f in folder.iterdir() if f.name.endswith(".toml"))


def _is_path(name_or_path: str | Path) -> bool:
    text = str(name_or_path)
    return isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text or "\\" in text


def _load(kind: str, name_or_path: str | Path, default: str, build: Callable[[Table, str, str], P]) -> P:
    if _is_path(name_or_path):
        path = Path(name_or_path)
        if not path.is_file():
            raise ProfileError(f"{kind[:-1]} profile file {str(path)!r} does not exist")
        data, source, stem = path.read_bytes(), str(path), path.stem
    else:
        name = default if name_or_path == "default" else str(name_or_path)
        resource = resources.files(__name__) / kind / f"{name}.toml"
        if not resource.is_file():
            shipped = ", ".join(_names(kind))
            raise ProfileError(
                f"unknown {kind[:-1]} profile {name!r}: stackcad ships {shipped}; "
                f"or pass the path to your own .toml file"
            )
        data, source, stem = resource.read_bytes(), f"{kind}/{name}.toml", name
    return _built(data, source, stem, build)


@functools.lru_cache(maxsize=64)
def _built(data: bytes, source: str, stem: str, build: Callable[[Table, str, str], P]) -> P:
    """The profile a file's bytes give, parsed once: a compile asks for the same few profiles
    a dozen times, and profiles are frozen. A changed file has other bytes, so it is read anew."""
    try:
        parsed = tomllib.loads(data.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ProfileError(f"{source}: not valid TOML: {exc}") from None
    return build(Table(parsed, source), stem, source)
