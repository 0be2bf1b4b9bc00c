"""Build every example, draw the README's pictures and write its table of examples.

    python scripts/make_readme_images.py            # pictures in docs/images, table in README.md
    python scripts/make_readme_images.py --check    # fail if README.md's table is out of date

Each example in examples/ is compiled on the default machine and material and verified;
docs/images/<name>.png is its preview (scissors also as .svg, reproducible byte for byte),
and the table between ``<!-- examples -->`` and ``<!-- /examples -->`` in README.md lists
sheets, bodies, operations, stages and the estimated job time (``job.estimate()``) next to
the time the LaserStacker paper reports. Nothing else in README.md is touched; the markers
are added at its end if missing.
"""

from __future__ import annotations

import argparse
import runpy
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
IMAGES = ROOT / "docs" / "images"
README = ROOT / "README.md"
BEGIN, END = "<!-- examples -->", "<!-- /examples -->"

PAPER = {
    # example: (what the paper shows, its reported time)
    "scissors": ("Figures 1c, 2-4, 8-11", "3 min"),
    "pinball": ("Figure 1a", "10 min; 14 min with thicker sheets"),
    "campus": ("Figure 1b", "7 min"),
    "robot": ("Figure 12a", "2.5 min"),
    "horse": ("Figure 12b", "2.5 min"),
    "air_hockey": ("Figure 12c", "not given"),
}
ORDER = list(PAPER)

NOTES = """\
Times are laser time, `job.estimate()`, on the default machine and material (ULS VLS3.50
profile, acrylic-3mm), which are not calibrated (see `docs/calibration.md`), so read them as
proportions rather than minutes on your cutter; the report adds an allowance per manual step
(laying sheets, focusing, removing surplus, table moves). Every pen runs at the energy per mm
the speed model asks (within 2 %), which on the ULS's coarse speed steps means lower power at
a slower step. The paper's times are for its own designs, whose sizes it does not give.

The campus and the air hockey table are the paper's pyramids: no heals. The scissors'
blade, the robot's arms and the pinball's flippers turn on the paper's axle with cover: the
circle is cut (the kerf is the running clearance, nothing trims the bore) and a spiral inside
it welds the axle down. In one stage the circle's cut would go through the cover, and its heal
would bridge the gap the release outside it doubles, right over the moving part's clearance:
neither is proven (see "Assumed process figures"), so the cover's sheet goes on in a second
stage, after the circle is cut, and is welded to the axle by a ring healed inside the cover.
That is one more operator step, and less laser time, as each cut goes through fewer sheets. The scissors' top blade shares the bottom blade's outline, so the release that frees
it trims it by 0.2 mm; verify says so, and `stack.compile(stages="incremental")` (the bottom
blade cut alone first) makes it at size, for one more operator step. The horse needs two stages, as in the paper: its body
covers the surplus between the gears, which is the only piece taken out before the top sheet
goes on (the frame stays in place). Every op of every example is needed: deleting any op, or
flipping the side of a release or heal, fails verify (`tests/test_mutations.py`;
`scripts/every_op_needed.py` deletes each op with its releases and heals over every example,
master example and the tests' models, `tests/test_every_op_needed.py` over a few small ones).
A lid laid in a later stage is welded along its own outline where it lies over walls cut
before (no inset ring and no heal), and every release's sliver is at most a kerf wide, dented
into the sharp inside corners an offset cannot follow, so that it evaporates; verify refuses a
release whose sliver is wider. The campus and the air hockey table would pass in one stage,
but a break spares most of their releases: the campus cuts sheets 0-1 before 2-3 (8:23 in
all, laser and manual steps, against 14:28 in one stage), the air hockey table its sheet 0
alone (6:29 against 8:33), each for one more operator step; `"auto"` takes a break that
saves more than 15 % of the job's time, and the report lists the plans it weighed."""


def build(name: str):
    t0 = time.perf_counter()
    ns = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__stackcad__")
    stack = ns["stack"]
    job = stack.compile()
    outcome = job.verify()
    if not outcome.ok:
        raise SystemExit(f"examples/{name}.py does not verify:\n{outcome}")
    return stack, job, time.perf_counter() - t0


def minutes(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m}:{s:02d}"


def row(name: str, job) -> str:
    from stackcad.process.ops import KINDS

    thick = sorted({m.thickness for m in job.sheet_maps})
    sheets = f"{len(job.sheet_maps)} x {thick[0]:g} mm" if len(thick) == 1 else f"{len(job.sheet_maps)} ({', '.join(f'{t:g}' for t in job.thicknesses)} mm)"
    counts = Counter(op.kind for op in job.ops)
    ops = ", ".join(f"{counts[k]} {k}" for k in KINDS if counts[k])
    figure, paper_time = PAPER.get(name, ("", "not in the paper"))
    picture = f"[picture](docs/images/{name}.png)"
    bounds = [r.polygon.bounds for m in job.sheet_maps for r in m.regions if r.label is not None]
    size = f"{max(b[2] for b in bounds) - min(b[0] for b in bounds):.0f} x {max(b[3] for b in bounds) - min(b[1] for b in bounds):.0f}"
    return (
        f"| [{name}](examples/{name}.py) | {figure} | {size} | {sheets} | {len(job.bodies)} | {ops} ({len(job.ops)}) "
        f"| {len(job.stages)} | {minutes(job.estimate())} | {paper_time} | {picture} |"
    )


def table(rows: list[str]) -> str:
    head = [
        BEGIN,
        "## Examples",
        "",
        "The paper's objects, each a model script in `examples/` that builds with",
        "`stackcad build examples/<name>.py -o out/<name>` and passes `verify`. Generated by",
        "`scripts/make_readme_images.py`.",
        "",
        "![The scissors: assembled, sheet by sheet, and the toolpaths](docs/images/scissors.png)",
        "",
        "| example | paper | size (mm) | sheets | bodies | operations | stages | estimated time | paper's time | |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    return "\n".join(head + rows + ["", NOTES, END])


def update_readme(block: str, check: bool) -> bool:
    text = README.read_text(encoding="utf-8") if README.exists() else ""
    if BEGIN in text and END in text:
        before, rest = text.split(BEGIN, 1)
        _, after = rest.split(END, 1)
        new = before + block + after
    else:
        new = text.rstrip("\n") + ("\n\n" if text else "") + block + "\n"
    if new == text:
        return True
    if check:
        return False
    README.write_text(new, encoding="utf-8")
    return True


def main(argv=None) -> int:
    from stackcad.preview import save_preview

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that README.md's table is current")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (scissors: 150)")
    args = parser.parse_args(argv)

    names = sorted((p.stem for p in EXAMPLES.glob("*.py")), key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))
    IMAGES.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in names:
        stack, job, seconds = build(name)
        rows.append(row(name, job))
        if not args.check:
            if name == "scissors":
                save_preview(job, IMAGES / "scissors.svg")
                _png(job, IMAGES / "scissors.png", 150)
            else:
                _png(job, IMAGES / f"{name}.png", args.dpi)
        print(f"{name}: {len(job.ops)} ops, {len(job.stages)} stage(s), estimate {minutes(job.estimate())}, built in {seconds:.1f} s")
    ok = update_readme(table(rows), args.check)
    if not ok:
        print("README.md's table of examples is out of date: run scripts/make_readme_images.py", file=sys.stderr)
        return 1
    return 0


def _png(job, path: Path, dpi: int) -> None:
    from stackcad.preview import to_png

    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(to_png(job, dpi=dpi))
    tmp.replace(path)


if __name__ == "__main__":
    sys.exit(main())
