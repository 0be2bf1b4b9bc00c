"""The ``stackcad`` group and its ``build`` and ``verify`` commands. Heavy modules load
inside the commands so ``--help`` is fast."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .exits import EXIT_ERROR, EXIT_FAILED_VERIFY, EXIT_INTERRUPTED, EXIT_OK
from .progress import shown


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line of ours: stackcad's own (``StackWarning``) by their message,
    others with their kind and the line that raised them; never the library's source line."""
    text = str(message)
    if category.__name__ != "StackWarning":
        text = f"{category.__name__}: {text} ({filename}:{lineno})"
    click.echo(f"stackcad: warning: {text}", err=True)


class _Group(click.Group):
    def invoke(self, ctx):
        import warnings

        with warnings.catch_warnings():  # the command's warnings as our lines; the caller's own handler after
            warnings.showwarning = _warning_line
            return self._invoke(ctx)

    def _invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.exceptions.ClickException, click.exceptions.Abort):
            raise  # click's own: usage errors print their usage and exit 2
        except KeyboardInterrupt as e:  # Ctrl-C, or a model that raised it: not "does not verify"
            if ctx.obj and ctx.obj.get("debug"):
                raise
            click.echo("stackcad: interrupted" + (f" {e}" if str(e) else ""), err=True)
            ctx.exit(EXIT_INTERRUPTED)
        except Exception as e:  # StackError: a short message; anything else too, unless --debug
            from ..errors import StackError

            if ctx.obj and ctx.obj.get("debug"):
                raise
            kind = "error" if isinstance(e, StackError) else f"internal error ({type(e).__name__})"
            click.echo(f"stackcad: {kind}: {e}", err=True)
            if not isinstance(e, StackError):
                click.echo("run again with --debug for the traceback", err=True)
            ctx.exit(EXIT_ERROR)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--debug", is_flag=True, help="Show tracebacks.")
@click.version_option(package_name="stackcad")
@click.pass_context
def main(ctx, debug):
    """Compile build123d models of stacked acrylic sheets into laser jobs that cut, weld, heal and release.

    Exit codes: 0 done, 1 the job does not verify, 2 bad input, 130 interrupted.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def _model_options(f, many: bool = False):
    """The options ``build`` and ``verify`` share; ``many``: MODEL may be given several times."""
    f = click.option(
        "-q", "--quiet", is_flag=True, help="No progress bar (it shows on a terminal once a build takes over 2 s)."
    )(f)
    f = click.option("--stack", "stack_name", metavar="NAME", help="Build only the Stack bound to this variable.")(f)
    f = click.option("--material", default=None, help="Material profile name or TOML path.")(f)
    f = click.option(
        "--machine", default=None, help="Machine profile name or TOML path (build: several, comma-separated)."
    )(f)
    f = click.option(
        "--stages", default="auto", type=click.Choice(["auto", "fewest", "fastest", "incremental"]), show_default=True,
        help="Staging: fewest stage breaks (auto: one more where it saves over 15 % of the job's time), "
        "the least laser time and manual steps, or one sheet per stage."
    )(f)
    f = click.option(
        "--order", default="auto", type=click.Choice(["auto", "fast", "thorough"]), show_default=True,
        expose_value=False, callback=_keep,
        help="Path order: fast (a few ms per path), thorough (PyVRP's tours too: seconds on large jobs), "
        "or auto (thorough only where the travel left to save is over 2 % of the laser time).",
    )(f)
    f = click.option(
        "--thickness", type=_THICKNESS, default=None, expose_value=False, callback=_keep,
        help="Sheet thickness in mm for drawings and meshes (.svg, .dxf, a mesh: default 3; .step: default from its "
        "heights); a mesh also takes 'adaptive' (2, 3 and 5 mm sheets, thin where its sections change fast). In a "
        "batch it applies to the drawings only (meshes count as drawings); model scripts keep their Stacks' thickness.",
    )(f)
    f = click.option(
        "--fit", type=click.Choice(["mid", "inside", "outside"]), default=None, expose_value=False, callback=_keep,
        help="A mesh (.stl, .3mf, .obj, .ply) or a curved .step: each sheet takes the section at mid-height, "
        "the common part of its sections, or their union (default for a mesh: mid).",
    )(f)
    f = click.option(
        "--scale", type=float, default=None, expose_value=False, callback=_keep,
        help="A mesh: multiply its coordinates to get mm (25.4 for inches). Default 1.",
    )(f)
    f = click.option(
        "--limit", "limits", multiple=True, metavar="NAME=VALUE", expose_value=False, callback=_limits,
        help="Raise an input limit for the files read, e.g. --limit svg_elements=50000 (README: Input limits). Repeatable.",
    )(f)
    path = click.Path(dir_okay=False, path_type=Path)
    f = click.argument("models", nargs=-1, required=True, type=path, metavar="MODEL...")(f) if many else click.argument("model", type=path)(f)
    return f


class _Thickness(click.ParamType):
    """mm, or ``adaptive`` (a mesh's sheets chosen from 2, 3 and 5 mm stock)."""

    name = "MM|adaptive"

    def convert(self, value, param, ctx):
        if isinstance(value, float) or value == "adaptive":
            return value
        try:
            return float(value)
        except ValueError:
            self.fail(f"{value!r} is not a number of mm or 'adaptive'", param, ctx)


_THICKNESS = _Thickness()


def _many(f):
    return _model_options(f, many=True)


def _keep(ctx, param, value):
    """Options the commands pass on without naming them (the drawing's --thickness, --fit, --scale)."""
    ctx.ensure_object(dict)[param.name] = value
    return value


def _limits(ctx, param, value):
    """``--limit NAME=VALUE``: checked now, applied while the model is read (``_load``)."""
    from ..process.limits import LimitError, parse

    try:
        ctx.ensure_object(dict)["limits"] = parse(value)
    except LimitError as e:
        raise click.BadParameter(str(e), param_hint="--limit") from None
    return value


def _load(model: Path, stack_name: str | None) -> dict:
    """What MODEL holds (``_read``), read within the input limits given with ``--limit``."""
    from ..process.limits import raised

    with raised((click.get_current_context().obj or {}).get("limits")):
        return _read(model, stack_name)


def _read(model: Path, stack_name: str | None) -> dict:
    """What MODEL holds: {variable: Stack} of a model script or drawing (cli.modelfile), or
    {name: Job} of a job file (``.json``: Job.from_json) to verify or export again."""
    from ..errors import ModelFileError

    if model.suffix.lower() == ".json":
        from ..job.job import Job

        job = Job.from_json(model)
        if stack_name not in (None, job.name):
            raise ModelFileError(f"{model} is a job file, which holds one job ('{job.name}'): leave out --stack")
        return {job.name: job}
    from .modelfile import load_stacks

    given = click.get_current_context().obj or {}
    try:
        return load_stacks(model, stack_name, thickness=given.get("thickness"), fit=given.get("fit"), scale=given.get("scale"))
    except SystemExit as e:  # the model's own sys.exit(): it is no build, successful or not
        raise ModelFileError(
            f"{_line_in(model, e)}: the model called sys.exit({e.code!r}) instead of defining its Stacks: "
            f'remove the call, or put it under if __name__ == "__main__":'
        ) from None
    except KeyboardInterrupt as e:
        raise KeyboardInterrupt(f"while running {_line_in(model, e)}") from None


def _line_in(model: Path, e: BaseException) -> str:
    """``model:line`` of the innermost frame of ``e``'s traceback in the model file."""
    import traceback

    frames = traceback.extract_tb(e.__traceback__)
    here = model.resolve()
    return next((f"{model}:{f.lineno}" for f in reversed(frames) if Path(f.filename).resolve() == here), str(model))


def _compile(model, stack_name, material, machine, stages, loaded: dict | None = None) -> dict:
    """{variable: (Stack or None, Job)} on one machine: the model's Stacks compiled, or the
    job file's job (``loaded``: what ``_load`` gave, to compile it for several machines)."""
    from ..job.job import Job
    from ..job.provenance import provenance
    from .modelfile import model_hash

    jobs = {}
    for var, stack in (_load(model, stack_name) if loaded is None else loaded).items():
        if isinstance(stack, Job):
            jobs[var] = (None, _job_on(stack, model, material, machine, stages))
            continue
        order = (click.get_current_context().obj or {}).get("order") or "auto"
        job = stack.compile(material=material, machine=machine, stages=stages, order=order)
        job.provenance = provenance(model_hash(model), "stackcad " + " ".join(sys.argv[1:]))
        jobs[var] = (stack, job)
    return jobs


def _job_on(job, model: Path, material, machine, stages):
    """A job read from a file, for ``machine`` (default: its own); it keeps its material."""
    import dataclasses

    from ..errors import ModelFileError
    from ..machine.profiles import load_machine

    ctx = click.get_current_context()
    if material is not None or ctx.get_parameter_source("stages") == click.core.ParameterSource.COMMANDLINE:
        raise ModelFileError(
            f"{model} is a compiled job: its ops and process numbers come from material {job.material}, so "
            f"--material and --stages do not apply; build the model again to change them"
        )
    if machine is None:
        return job
    ref = str(Path(machine).resolve()) if str(machine).endswith(".toml") else load_machine(machine).name
    return dataclasses.replace(job, machine=ref)


def _machines(machine: str | None) -> list[str | None]:
    """``--machine a,b``: each one (duplicates once); ``[None]`` for the default."""
    if machine is None:
        return [None]
    names = list(dict.fromkeys(m.strip() for m in machine.split(",") if m.strip()))
    if not names:
        raise click.BadParameter("give a machine profile name or TOML path", param_hint="--machine")
    return names


@main.command()
@_many
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), help="Write the job's files here.")
@click.option(
    "--format", "formats", default=None,
    help="Comma-separated: svg,las,lbrn2,gcode,dxf, or all (default: the machine's; all: every one it takes).",
)
@click.option("--preview", type=click.Path(dir_okay=False, path_type=Path), help="Write a picture (.png or .svg).")
@click.option(
    "--force", is_flag=True,
    help="Write the files even if the job does not verify (exit 1 still), or into a folder holding files stackcad did not write.",
)
@click.option(
    "--no-wait", is_flag=True,
    help="Fail at once, naming its pid, if another build is writing the -o folder (default: wait for it).",
)
@click.option(
    "-j", "--jobs", "workers", type=click.IntRange(min=1), default=None,
    help="With several models: how many to build at once (default: one per CPU).",
)
@click.pass_context
def build(ctx, models, stack_name, material, machine, stages, output, formats, preview, force, no_wait, workers, quiet):
    """Compile MODEL (a .py file defining Stacks, or a drawing: .svg, .dxf, .step), print the report, write files with -o.

    MODEL may also be a job file (job.json): it is verified and exported again.
    Everything is checked first: the formats, the preview's name, the output folder, every
    Stack's compile and verify, and every file rendered in memory. Only then is anything
    written, the folder at once, and nothing is written for a job that does not verify
    unless --force. The folder is stackcad's: its .stackcad.json lists what it wrote, a new
    build replaces exactly that, and a folder holding other files is refused unless --force.
    With several Stacks, each gets a subfolder; with several machines (--machine a,b), each
    machine does.

    With several models (stackcad build a.py b.py ... -o DIR [-j N]), they are built at once
    in separate processes, each as if built alone into DIR/<model name>; their reports
    follow in the order given, then a summary table. The exit status is the worst of theirs.
    """
    if len(models) > 1:
        from .batch import build_many

        sys.exit(build_many(ctx, models, output, preview, workers, quiet, run=run_build))
    model = models[0]
    with shown(model.name, quiet):
        _build(model, stack_name, material, machine, stages, output, formats, preview, force, no_wait)


def _build(model, stack_name, material, machine, stages, output, formats, preview, force, no_wait=False):
    """``build`` of one model (exits with its status)."""
    from .. import export
    from ..machine.profiles import as_machine, as_material
    from ..process.progress import step

    built = click.get_current_context().ensure_object(dict).setdefault("built", [])
    fmts = [f.strip() for f in formats.split(",") if f.strip()] if formats else None
    if preview is not None and preview.suffix.lower() not in (".png", ".svg"):
        raise click.BadParameter(f"{preview}: give a .png or .svg file name", param_hint="--preview")
    if fmts == ["all"]:
        fmts = "all"
    for fmt in fmts if isinstance(fmts, list) else ():
        if fmt not in export.WRITERS:
            choices = ", ".join([*export.WRITERS, "all"])
            raise click.BadParameter(f"unknown format {fmt!r}: choose from {choices}", param_hint="--format")
    machines = _machines(machine)
    if output is not None:  # one build at a time into a folder: held until this command ends
        say = lambda message: click.echo(f"stackcad: {message}", err=True)  # noqa: E731
        click.get_current_context().with_resource(export.files.locked(output, wait=not no_wait, say=say))
        export.files.precheck(output, force)  # a folder that will be refused, before the compile
    with step("running the model"):
        loaded = _load(model, stack_name)
    failed, folder, pictures = False, {}, {}
    for k, mach_name in enumerate(machines):
        jobs = _compile(model, stack_name, material, mach_name, stages, loaded)
        for var, (stack, job) in jobs.items():
            click.echo(stack.summary() if stack is not None else _job_summary(job, model))
            with step(f"verifying {job.name}"):
                outcome = job.verify()
            click.echo(_report(job, outcome))
            failed |= not outcome.ok
            built.append(_built(var, job, outcome))
            mach = as_machine(None, job.machine)
            if output is not None:  # rendered now, written once everything has passed
                stem = export.files.safe_name(job.name)
                chosen = list(mach.formats) if fmts == "all" else fmts
                rendered = export.outputs(job, mach, as_material(None, job.material), chosen, stem)
                parts = [export.files.safe_name(mach.name)] if len(machines) > 1 else []
                sub = "/".join(parts + ([var] if len(jobs) > 1 else []))
                info = {"name": stem, "model": str(model), "stack": var}
                folder.update(export.files.nested(sub, rendered, **info) if sub else rendered)
                top = {"model": str(model)} if sub else info  # a folder of folders names no one stack
            if preview is not None and k == 0:
                from ..preview import to_png, to_svg

                out = preview.with_name(f"{preview.stem}.{var}{preview.suffix}") if len(jobs) > 1 else preview
                pictures[out] = to_png(job) if out.suffix.lower() == ".png" else to_svg(job).encode("utf-8")
    if output is not None:  # a picture inside the folder is one of its files
        for out in list(pictures):
            inside = _inside(out, output)
            if inside is not None:
                folder[inside] = pictures.pop(out)
    if failed and not force:
        if folder or pictures:
            click.echo("not writing files: the job does not verify (--force writes them anyway)", err=True)
        sys.exit(EXIT_FAILED_VERIFY)
    if output is not None:
        written = export.files.commit(output, folder, force=force, **top)
        count = sum(1 for p in written if p.name != export.files.MANIFEST)
        click.echo(f"wrote {count} files to {output}")
    for out, data in pictures.items():
        _write_atomic(out, data)
        click.echo(f"wrote {out}")
    sys.exit(EXIT_FAILED_VERIFY if failed else EXIT_OK)


def run_build(args: list[str]) -> tuple[int, str, list[dict], float]:
    """``stackcad <args>`` (one model's build) in this process, as a batch's worker runs it:
    (exit status, what it printed, its jobs (``_built``), seconds)."""
    import contextlib
    import io
    import time

    out, obj = io.StringIO(), {}
    start = time.perf_counter()
    argv, sys.argv = sys.argv, ["stackcad", *args]  # job.json records the command that made it
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            try:
                code = main.main(args, prog_name="stackcad", standalone_mode=False, obj=obj) or 0
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else EXIT_ERROR)
            except click.ClickException as e:  # a usage error, as click would print it
                e.show()
                code = e.exit_code
            except (KeyboardInterrupt, click.exceptions.Abort):
                code = EXIT_INTERRUPTED
    finally:
        sys.argv = argv
    return code, out.getvalue(), obj.get("built", []), time.perf_counter() - start


def _built(var: str, job, outcome) -> dict:
    """What the batch summary shows of one built job."""
    return {
        "stack": var, "ops": len(job.ops), "stages": len(job.stages), "ok": outcome.ok,
        "seconds": (job.extras.get("time") or {}).get("seconds"), "machine": job.machine,
    }


def _inside(path: Path, folder: Path) -> str | None:
    """``path`` relative to ``folder`` (with ``/``), if it lies inside it."""
    try:
        return path.resolve().relative_to(folder.resolve()).as_posix()
    except ValueError:
        return None


def _write_atomic(path: Path, data: bytes) -> None:
    from ..errors import OutputError

    tmp = path.with_name(f".{path.name}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(data)
        tmp.replace(path)
    except OSError as e:
        why = e.strerror[0].lower() + e.strerror[1:] if e.strerror else str(e)
        raise OutputError(f"cannot write {path}: {why}") from None
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass


@main.command()
@_model_options
def verify(model, stack_name, material, machine, stages, quiet):
    """Simulate MODEL's job and print what comes out, piece by piece; exit 1 if it fails.

    MODEL is a model script, a drawing, or a job file (job.json), simulated as it is.
    """
    from ..process.progress import step

    failed = False
    with shown(model.name, quiet):
        with step("running the model"):
            loaded = _load(model, stack_name)
        for mach_name in _machines(machine):
            for var, (stack, job) in _compile(model, stack_name, material, mach_name, stages, loaded).items():
                with step(f"verifying {job.name}"):
                    outcome = job.verify()
                click.echo(f"{var}: " + str(outcome))
                failed |= not outcome.ok
    sys.exit(EXIT_FAILED_VERIFY if failed else EXIT_OK)


def _job_summary(job, model: Path) -> str:
    n = len(job.stages)
    return (
        f"job '{job.name}' read from {model}: {len(job.sheet_maps)} sheets "
        f"({', '.join(f'{t:g}' for t in job.thicknesses)} mm), work area {job.width:g} x {job.height:g} mm, "
        f"{len(job.bodies)} bodies, {len(job.ops)} ops in {n} stage{'s' if n != 1 else ''}, "
        f"material {job.material}, machine {job.machine}"
    )


def _report(job, outcome) -> str:
    from ..job.report import report

    return report(job, outcome)
