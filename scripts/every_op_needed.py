"""Every op needed: over the examples, every master's example and the tests' lid models,
delete each op (with the releases and heals that hang on it) and simulate: a plan that
still passes verify wastes laser time. Each model is compiled once; the mutants are only
simulated.

    python scripts/every_op_needed.py [name ...]

Prints, per model, its stages, op counts and time, and the deletions that still pass;
exits 1 if any does.
"""

from __future__ import annotations

import runpy
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

EXAMPLES = ["scissors", "pinball", "campus", "robot", "horse", "air_hockey"]


def models() -> dict:
    """name -> a function making the model's Stack."""
    import lidmodels

    from stackcad.masters.examples import EXAMPLES as MASTERS

    out = {}
    for name in EXAMPLES:
        out[name] = lambda name=name: runpy.run_path(str(ROOT / "examples" / f"{name}.py"), run_name="__stackcad__")["stack"]
    for name in sorted(MASTERS):
        out[f"master {name}"] = lambda name=name: MASTERS[name]()[0]
    for name, make in lidmodels.MODELS.items():
        out[f"test {name}"] = make
    out["test ok_two_sheets"] = lambda: runpy.run_path(str(ROOT / "tests" / "cases" / "ok_two_sheets.py"))["stack"]
    return out


def deletions(ops):
    """(op id, the ops without it and its children) for every op."""
    children: dict[int, list[int]] = {}
    for op in ops:
        if op.parent is not None:
            children.setdefault(op.parent, []).append(op.id)
    for op in ops:
        gone, todo = set(), [op.id]
        while todo:
            i = todo.pop()
            gone.add(i)
            todo += children.get(i, [])
        yield op, [o for o in ops if o.id not in gone]


def surviving(job) -> list[str]:
    """The deletions after which the job still verifies."""
    from stackcad.simulate import simulate

    return [
        f"{op.kind} {op.id}"
        for op, ops in deletions(job.ops)
        if simulate(job.sheet_maps, ops, job.stages, job.process).ok
    ]


def main(names: list[str]) -> int:
    found = 0
    for name, make in models().items():
        if names and name not in names and name.split()[-1] not in names:
            continue
        t = time.perf_counter()
        job = make().compile()
        ok = job.verify().ok
        kinds = Counter(op.kind for op in job.ops)
        left = surviving(job)
        found += len(left)
        counts = ", ".join(f"{kinds[k]} {k}" for k in ("cut", "weld", "release", "heal") if kinds[k])
        print(
            f"{name}: {'ok' if ok else 'FAILS VERIFY'}, stages ending {[s.top for s in job.stages]}, {len(job.ops)} ops "
            f"({counts}), {job.estimate():.1f} s; deletable: {', '.join(left) or 'none'} "
            f"[{time.perf_counter() - t:.0f} s]",
            flush=True,
        )
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
