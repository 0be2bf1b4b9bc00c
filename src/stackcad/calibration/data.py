"""Calibration measurements: the CSV file an operator fills in at the machine.

One row per measurement: the fastest speed at which a square of the calibration pattern
still welded onto its base, for one sheet thickness and one weld height.

=================  ========  ==========================================================
column             required  meaning
=================  ========  ==========================================================
``thickness_mm``   yes       sheet thickness in mm (every sheet of the stack alike)
``height_sheets``  yes       weld height: how many sheets the laser went through above
                             the welded interface (1, 2, ...); the pattern's square
                             ``n`` sheets high is welded at height ``n``
``speed_mm_s``     yes       fastest speed (mm/s) that still welded; empty = not
                             measured (the row is skipped, and the fit says so)
``notes``          no        free text (which ladder step, sheet batch, ...)
=================  ========  ==========================================================

The first row that is not blank and not a comment (``#`` in the first column) is the
header; columns may come in any order, other columns are refused (usually a typo). Lines
are counted from 1, comments and blank lines included, so a message's line number is the
one an editor shows. Repeated (thickness, height) rows are repeated measurements; the fit
uses each of them.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator, Sequence, Union

from ..errors import StackError

COLUMNS: tuple[str, ...] = ("thickness_mm", "height_sheets", "speed_mm_s", "notes")
"""The columns of a measurement file, in the order stackcad writes them."""
REQUIRED: tuple[str, ...] = COLUMNS[:3]


class CalibrationError(StackError):
    """Calibration cannot go on: unusable measurements, a fit that fails, a pattern that cannot be made."""


class MeasurementError(CalibrationError):
    """A measurement file is malformed; the message names the file, the line and what to change.

    Attributes:
        source: the file (or ``"<data>"``).
        line: 1-based line number in the file, or None when the problem is not one line.
    """

    def __init__(self, message: str, source: str = "<data>", line: int | None = None) -> None:
        where = f"{source}, line {line}" if line is not None else source
        super().__init__(f"{where}: {message}")
        self.source = source
        self.line = line


@dataclass(frozen=True)
class Measurement:
    """One measured weld: the fastest speed that welded ``height`` sheets of ``thickness`` mm.

    Attributes:
        thickness: sheet thickness, mm.
        height: sheets cut through above the welded interface.
        speed: fastest speed that still welded, mm/s.
        notes: free text.
        line: the line of the CSV file it came from (0 when not from a file).
    """

    thickness: float
    height: int
    speed: float
    notes: str = ""
    line: int = 0


@dataclass(frozen=True)
class Measurements:
    """The rows of one measurement file.

    Attributes:
        rows: the measurements, in file order.
        skipped: line numbers of rows left without a speed (not measured).
        source: where they were read from.
    """

    rows: tuple[Measurement, ...]
    skipped: tuple[int, ...] = ()
    source: str = "<data>"

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[Measurement]:
        return iter(self.rows)

    @property
    def thicknesses(self) -> list[float]:
        """The distinct thicknesses, thinnest first."""
        return sorted({m.thickness for m in self.rows})

    def at(self, thickness: float) -> list[Measurement]:
        """The rows of one thickness."""
        return [m for m in self.rows if m.thickness == thickness]


MeasurementsLike = Union[str, Path, Measurements, Iterable[Union[Measurement, tuple, dict]]]
"""What :func:`as_measurements` (and the fit) accepts."""


def read_measurements(source: str | Path, *, text: str | None = None) -> Measurements:
    """Read and check a measurement CSV file.

    Args:
        source: path of the file (also the name messages use).
        text: the file's contents, when already in memory; ``source`` then only names it.

    Raises:
        MeasurementError: a missing or unknown column, a value that is not a number or out
            of range, a row with too many fields, or no measurement at all. The message
            names the line and says what to change.
    """
    name = str(source)
    if text is None:
        path = Path(source)
        if not path.is_file():
            raise MeasurementError("no such file: give the path of your measurements CSV", name)
        try:
            text = path.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as exc:
            raise MeasurementError(f"not UTF-8 text ({exc.reason}): save the file as UTF-8 CSV", name) from None
    rows: list[Measurement] = []
    skipped: list[int] = []
    header: dict[str, int] | None = None
    for line, fields in _records(text):
        if header is None:
            header = _header(fields, name, line)
            continue
        if len(fields) > len(header):
            raise MeasurementError(
                f"{len(fields)} fields, but the header has {len(header)} ({', '.join(header)}): "
                f"quote a note that holds a comma",
                name,
                line,
            )
        cell = {col: (fields[i].strip() if i < len(fields) else "") for col, i in header.items()}
        if not cell["speed_mm_s"]:
            skipped.append(line)
            continue
        rows.append(
            Measurement(
                thickness=_number(cell, "thickness_mm", name, line, "the sheet thickness in mm, e.g. 3"),
                height=_height(cell, name, line),
                speed=_speed(cell, name, line),
                notes=cell.get("notes", ""),
                line=line,
            )
        )
    if header is None:
        raise MeasurementError(f"the file is empty: it needs a header ({','.join(COLUMNS)}) and one row per measurement", name)
    if not rows:
        hint = f" (lines {_span(skipped)} have no speed yet)" if skipped else ""
        raise MeasurementError(f"no measurements{hint}: fill in speed_mm_s, the fastest speed that welded", name)
    return Measurements(tuple(rows), tuple(skipped), name)


def as_measurements(data: "MeasurementsLike") -> Measurements:
    """``data`` as :class:`Measurements`: a CSV path, Measurements, or rows.

    Rows may be :class:`Measurement` objects, ``(thickness, height, speed[, notes])``
    tuples or dicts with the CSV's column names. They are checked like a file's rows,
    numbered from 1 in messages.
    """
    if isinstance(data, Measurements):
        return data
    if isinstance(data, (str, Path)):
        return read_measurements(data)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in data:
        if isinstance(row, Measurement):
            writer.writerow([repr(row.thickness), row.height, repr(row.speed), row.notes])
        elif isinstance(row, dict):
            writer.writerow([_cell(row.get(col, "")) for col in COLUMNS])
        else:
            writer.writerow([_cell(v) for v in row])
    return read_measurements("<data>", text=out.getvalue())


def write_template(thickness: float, heights: Sequence[int], notes: Sequence[str] = ()) -> str:
    """A measurement file to fill in: one row per height, speeds empty, ``notes`` per row."""
    out = io.StringIO()
    out.write(
        "# stackcad calibration measurements (docs/calibration.md).\n"
        "# For every height, write the FASTEST speed (mm/s) at which the square still welded\n"
        "# onto its base (it cannot be pried off). Leave a speed empty if you did not measure it.\n"
        "# Add rows for other thicknesses to fit a and b; then: stackcad calibrate fit THIS.csv -o my.toml\n"
    )
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for i, height in enumerate(heights):
        writer.writerow([f"{thickness:g}", height, "", notes[i] if i < len(notes) else ""])
    return out.getvalue()


def _records(text: str) -> Iterator[tuple[int, list[str]]]:
    """(line number, fields) of every CSV record that is not blank or a comment."""
    physical: list[int] = []

    def lines() -> Iterator[str]:
        for number, line in enumerate(io.StringIO(text), start=1):
            if line.strip() and not line.lstrip().startswith("#"):
                physical.append(number)
                yield line

    reader = csv.reader(lines())
    consumed = 0
    for fields in reader:
        start = physical[consumed]
        consumed = reader.line_num
        if any(f.strip() for f in fields):
            yield start, fields


def _header(fields: list[str], source: str, line: int) -> dict[str, int]:
    names = [f.strip().lower() for f in fields]
    unknown = [n for n in names if n not in COLUMNS]
    if unknown:
        sep = " (is the file separated by ';' or tabs? use commas)" if any(c in ";\t" for n in names for c in n) else ""
        raise MeasurementError(
            f"unknown column {unknown[0]!r}{sep}: the columns are {', '.join(COLUMNS)} (notes optional)", source, line
        )
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MeasurementError(f"column {twice[0]!r} appears twice in the header", source, line)
    missing = [c for c in REQUIRED if c not in names]
    if missing:
        raise MeasurementError(
            f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)}: the header must name "
            f"{', '.join(REQUIRED)} (and optionally notes)",
            source,
            line,
        )
    return {n: i for i, n in enumerate(names)}


def _float(cell: dict[str, str], column: str, source: str, line: int, what: str) -> float:
    text = cell[column]
    try:
        value = float(text)
    except ValueError:
        raise MeasurementError(f"{column} is {text!r}, not a number: give {what}", source, line) from None
    if not math.isfinite(value):
        raise MeasurementError(f"{column} is {text!r}: give {what}", source, line)
    return value


def _number(cell: dict[str, str], column: str, source: str, line: int, what: str) -> float:
    if not cell[column]:
        raise MeasurementError(f"{column} is empty: give {what}", source, line)
    value = _float(cell, column, source, line, what)
    if value <= 0:
        raise MeasurementError(f"{column} is {value:g}: give {what} (a positive number)", source, line)
    return value


def _height(cell: dict[str, str], source: str, line: int) -> int:
    what = "the number of sheets welded through, a whole number 1, 2, ..."
    value = _number(cell, "height_sheets", source, line, what)
    if value != int(value):
        raise MeasurementError(f"height_sheets is {value:g}: give {what}", source, line)
    return int(value)


def _speed(cell: dict[str, str], source: str, line: int) -> float:
    what = "the fastest speed that welded, in mm/s"
    value = _float(cell, "speed_mm_s", source, line, what)
    if value <= 0:
        raise MeasurementError(f"speed_mm_s is {value:g}: give {what} (a positive number)", source, line)
    if value <= 1.0:
        raise MeasurementError(
            f"speed_mm_s is {value:g}: the speed model S_(n+1) = S_n^(a t + b) never falls to 1 mm/s or below "
            f"(its fixed point), so it cannot fit this; check the unit is mm/s, not m/s or % of the machine's maximum",
            source,
            line,
        )
    return value


def _cell(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _span(lines: Sequence[int]) -> str:
    return ", ".join(str(n) for n in lines[:5]) + (", ..." if len(lines) > 5 else "")


__all__ = [
    "COLUMNS",
    "CalibrationError",
    "Measurement",
    "MeasurementError",
    "Measurements",
    "MeasurementsLike",
    "as_measurements",
    "read_measurements",
    "write_template",
]
