"""``stackcad build a.py b.py ... -o DIR [-j N]``: several models built at once, each in a
process of a pool, each exactly as ``stackcad build MODEL -o DIR/<model name>`` would build it
alone (the same options, the same files, the same job.json, command line included); their
reports in the order given, then a summary table; the exit status the worst of theirs
(0 done < 1 does not verify < 2 bad input < 130 interrupted)."""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import click

from .exits import EXIT_ERROR, OUTCOME
from .modelfile import DRAWINGS


@dataclass
class Built:
    """One model's build: its exit status, what it printed, its jobs (``main._built``), seconds."""

    model: Path
    name: str
    args: list[str]
    code: int = EXIT_ERROR
    output: str = ""
    jobs: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def build_many(ctx: click.Context, models: tuple[Path, ...], output: Path | None, preview: Path | None,
               workers: int | None, quiet: bool, run: Callable[[list[str]], tuple]) -> int:
    """Build ``models`` with ``ctx``'s options, ``workers`` at a time, each by ``run`` (a
    module-level function, ``main.run_build``, so the pool can send it); print each report
    and the summary; return the worst exit status."""
    from ..export.files import safe_name
    from ..process.progress import advance, step
    from .progress import shown

    names = [safe_name(m.stem) for m in models]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        same = ", ".join(str(m) for m, n in zip(models, names) if n in twice)
        raise click.BadParameter(
            f"{same} would share the folder {twice[0]}: each model gets DIR/<its file name>; rename one",
            param_hint="MODELS",
        )
    common = _options(ctx)
    # --thickness, --fit and --scale are the drawings' and meshes' (a script's Stack has its own): given to them alone
    shaped = {key: (ctx.obj or {}).get(key) for key in ("thickness", "fit", "scale")}
    shaping = [a for key, value in shaped.items() if value is not None
               for a in (f"--{key}", value if isinstance(value, str) else repr(value))]
    drawn = [m.suffix.lower() in DRAWINGS for m in models]
    if shaping and not any(drawn):
        raise click.BadParameter(
            f"is for drawings and meshes ({', '.join(DRAWINGS)}), and none is given: a model script gives its "
            "Stack's thickness and its parts' fit=",
            param_hint="--" + next(key for key, value in shaped.items() if value is not None),
        )
    batch = []
    for model, name, drawing in zip(models, names, drawn):
        args = ["build", str(model), *common]
        args += shaping if drawing else []
        args += ["-o", str(output / name)] if output is not None else []
        args += ["--preview", str(preview.with_name(f"{preview.stem}.{name}{preview.suffix}"))] if preview else []
        batch.append(Built(model, name, args))
    workers = min(workers or os.cpu_count() or 1, len(models))
    debug = bool((ctx.obj or {}).get("debug"))
    start = time.perf_counter()
    pool = ProcessPoolExecutor(workers, mp_context=_context())
    try:
        futures = [pool.submit(run, (["--debug"] if debug else []) + b.args) for b in batch]
        with shown("stackcad build", quiet), step(f"{len(models)} models, {workers} at a time", total=len(models)):
            for b, future in zip(batch, futures):
                try:
                    b.code, b.output, b.jobs, b.seconds = future.result()
                except BrokenProcessPool as e:  # the worker died (killed, out of memory, a crash in a kernel)
                    b.output = f"stackcad: internal error ({type(e).__name__}): its worker process died: {e}\n"
                click.echo(f"== {b.model}: {OUTCOME.get(b.code, f'exit {b.code}')} ({b.seconds:.1f} s)")
                click.echo(b.output, nl=False)
                advance()
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    click.echo(summary(batch, output, time.perf_counter() - start, workers))
    return max(b.code for b in batch)


def _context():
    """Workers start from a fresh server process where the platform has one (no threads of
    ours copied into them), else from scratch."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _options(ctx: click.Context) -> list[str]:
    """The options of this ``build`` as each model's own command line (those given only:
    a job file refuses --stages even at its default); --thickness, --fit and --scale aside, for drawings only."""
    p = ctx.params
    given = {name for name in p if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE}
    out: list[str] = []
    for name, flag in (("stack_name", "--stack"), ("material", "--material"), ("machine", "--machine"),
                       ("stages", "--stages"), ("formats", "--format")):
        if name in given and p[name] is not None:
            out += [flag, str(p[name])]
    order = (ctx.obj or {}).get("order")
    out += ["--order", order] if order not in (None, "auto") else []
    out += ["--force"] if p.get("force") else []
    out += ["--no-wait"] if p.get("no_wait") else []
    for name, value in ((ctx.obj or {}).get("limits") or {}).items():
        out += ["--limit", f"{name}={value}"]
    return out


def summary(batch: list[Built], output: Path | None, seconds: float, workers: int) -> str:
    """The table after the reports: one row per job (a model may hold several)."""
    from ..job.timing import fmt_time

    head = ["model", "stack", "result", "ops", "stages", "laser time", "build s", "folder"]
    rows = []
    for b in batch:
        wrote = output is not None and (b.code == 0 or (b.code == 1 and "--force" in b.args))
        folder = str(output / b.name) if wrote else "-"
        for n, job in enumerate(b.jobs or [{}]):
            ok = job.get("ok")
            result = OUTCOME.get(b.code, f"exit {b.code}") if ok is None or b.code > 1 else ("ok" if ok else "does not verify")
            laser = job.get("seconds")
            rows.append([
                str(b.model) if n == 0 else "", job.get("stack", "-"), result, str(job.get("ops", "-")),
                str(job.get("stages", "-")), fmt_time(laser) if laser is not None else "-",
                f"{b.seconds:.1f}" if n == 0 else "", folder if n == 0 else "",
            ])
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [head, [""] * len(head), *rows]]
    lines[1] = "  ".join("-" * w for w in widths)
    worst = max(b.code for b in batch)
    lines.append(
        f"{len(batch)} models in {seconds:.1f} s ({workers} at a time): "
        + ", ".join(f"{sum(b.code == c for b in batch)} {OUTCOME.get(c, f'exit {c}')}" for c in sorted({b.code for b in batch}))
        + f"; exit {worst}"
    )
    return "\n".join(lines)
