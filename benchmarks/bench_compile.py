"""Benchmark 3: compile time against build123d alone sectioning the same model.

stackcad's time is what it does with the user's solids: slice every part's B-rep into
per-sheet footprints (``slicing.slice_part``), then ``Stack.compile`` (sheet maps, plan,
stages, the simulation that checks the plan, path order; the path order's share is shown
too). The baseline is build123d alone: ``section`` of all the parts' solids at every
sheet's mid-height. Best of five of each, the two alternating (``common.best_of_both``: the
machine's slow spells then fall on both sides of the ratio).

Run:  .venv/bin/python benchmarks/bench_compile.py
"""

from __future__ import annotations

import dataclasses
import statistics

from common import best_of, best_of_both, models, table, verdict

TARGET = 2.0
"""Geometric mean of stackcad / build123d over the models."""
WORST = 4.0
"""No model above this."""


def stackcad_compile(stack) -> None:
    from stackcad.model.slicing import slice_part

    for part in stack.parts:
        slice_part(part.name, part.shape, stack.boundaries, stack.tolerance, stack.snap)
    stack._invalidate()  # the sheet maps are rebuilt from the footprints, as on first compile
    stack.compile()


def build123d_sections(stack) -> None:
    from build123d import Compound, Plane, section

    solids = Compound([part.shape for part in stack.parts])
    for sheet in stack.sheets:
        section(solids, section_by=Plane.XY.offset(sheet.z + sheet.thickness / 2))


def main() -> list[list]:
    rows = []
    for m in models():
        ours, base = best_of_both(lambda: stackcad_compile(m.stack), lambda: build123d_sections(m.stack))
        order = best_of(lambda: dataclasses.replace(m.job).optimise())  # its share of compile
        rows.append([m.name, len(m.stack.parts), len(m.stack.sheets), f"{ours:.2f}", f"{order:.2f}",
                     f"{base:.2f}", ours / base])
    print("3. compile time (s): stackcad vs build123d sectioning every sheet (target geometric mean <= %.0f, "
          "none above %.0f)" % (TARGET, WORST))
    print(table(["model", "parts", "sheets", "stackcad", "of which order", "build123d", "ratio"], rows))
    ratio = statistics.geometric_mean(r[-1] for r in rows)
    worst = max(rows, key=lambda r: r[-1])
    print(f"geometric mean ratio {ratio:.2f}: {verdict(ratio, TARGET)}; worst {worst[0]} {worst[-1]:.2f} "
          f"(target <= {WORST:.0f}): {verdict(worst[-1], WORST)}")
    return rows


if __name__ == "__main__":
    main()
