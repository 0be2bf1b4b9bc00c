"""The ``stackcad`` group and its ``build`` and ``verify`` commands. Heavy modules load
inside the commands so ``--help`` is fast."""

from __future__ import annotations

import sys
from pathlib import Path

import click

EXIT_OK, EXIT_FAILED_VERIFY, EXIT_ERROR = 0, 1, 2
"""Exit codes: 0 done, 1 the job does not verify, 2 bad input (a StackError)."""


class _Group(click.Group):
    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.exceptions.ClickException, click.exceptions.Abort):
            raise  # click's own: usage errors print their usage and exit 2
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

    Exit codes: 0 done, 1 the job does not verify, 2 bad input.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def _model_options(f):
    f = click.option("--stack", "stack_name", metavar="NAME", help="Build only the Stack bound to this variable.")(f)
    f = click.option("--material", default=None, help="Material profile name or TOML path.")(f)
    f = click.option("--machine", default=None, help="Machine profile name or TOML path.")(f)
    f = click.option(
        "--stages", default="auto", type=click.Choice(["auto", "incremental"]), show_default=True, help="Staging."
    )(f)
    f = click.option(
        "--thickness", type=float, default=None, expose_value=False, callback=_keep,
        help="Sheet thickness in mm for a drawing (.svg, .dxf: default 3; .step: default from its heights).",
    )(f)
    f = click.argument("model", type=click.Path(dir_okay=False, path_type=Path))(f)
    return f


def _keep(ctx, param, value):
    """Options the commands pass on without naming them (the drawing's --thickness)."""
    ctx.ensure_object(dict)[param.name] = value
    return value


def _compile(model, stack_name, material, machine, stages):
    from ..job.provenance import provenance
    from .modelfile import load_stacks, model_hash

    jobs = {}
    thickness = (click.get_current_context().obj or {}).get("thickness")
    for var, stack in load_stacks(model, stack_name, thickness=thickness).items():
        job = stack.compile(material=material, machine=machine, stages=stages)
        job.provenance = provenance(model_hash(model), "stackcad " + " ".join(sys.argv[1:]))
        jobs[var] = (stack, job)
    return jobs


@main.command()
@_model_options
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), help="Write the job's files here.")
@click.option("--format", "formats", default=None, help="Comma-separated: svg,las,lbrn2,gcode,dxf (default: the machine's).")
@click.option("--preview", type=click.Path(dir_okay=False, path_type=Path), help="Write a picture (.png or .svg).")
@click.option("--force", is_flag=True, help="Write the files even if the job does not verify (exit 1 still).")
def build(model, stack_name, material, machine, stages, output, formats, preview, force):
    """Compile MODEL (a .py file defining Stacks, or a drawing: .svg, .dxf, .step), print the report, write files with -o.

    Everything is checked first: the formats, the preview's name, every Stack's compile and
    verify, and every file rendered in memory. Only then is anything written, and nothing
    is written for a job that does not verify unless --force.
    """
    from .. import export
    from ..machine.profiles import as_machine, as_material

    fmts = [f.strip() for f in formats.split(",") if f.strip()] if formats else None
    if preview is not None and preview.suffix.lower() not in (".png", ".svg"):
        raise click.BadParameter(f"{preview}: give a .png or .svg file name", param_hint="--preview")
    for fmt in fmts or ():
        if fmt not in export.WRITERS:
            raise click.BadParameter(f"unknown format {fmt!r}: choose from {', '.join(export.WRITERS)}", param_hint="--format")
    jobs = _compile(model, stack_name, material, machine, stages)
    failed, files, pictures = False, {}, {}
    for var, (stack, job) in jobs.items():
        click.echo(stack.summary())
        outcome = job.verify()
        click.echo(_report(job, outcome))
        failed |= not outcome.ok
        if output is not None:  # rendered now, written once everything has passed
            target = output / var if len(jobs) > 1 else output
            mach, mat = as_machine(None, job.machine), as_material(None, job.material)
            stem = export.files.safe_name(job.name)
            files[target] = (export.outputs(job, mach, mat, fmts, stem), stem)
        if preview is not None:
            from ..preview import to_png, to_svg

            out = preview.with_name(f"{preview.stem}.{var}{preview.suffix}") if len(jobs) > 1 else preview
            pictures[out] = to_png(job) if out.suffix.lower() == ".png" else to_svg(job).encode("utf-8")
    if failed and not force:
        if files or pictures:
            click.echo("not writing files: the job does not verify (--force writes them anyway)", err=True)
        sys.exit(EXIT_FAILED_VERIFY)
    for target, (rendered, stem) in files.items():
        written = export.files.commit(target, rendered, stem)
        click.echo(f"wrote {len(written)} files to {target}")
    for out, data in pictures.items():
        _write_atomic(out, data)
        click.echo(f"wrote {out}")
    sys.exit(EXIT_FAILED_VERIFY if failed else EXIT_OK)


def _write_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_bytes(data)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


@main.command()
@_model_options
def verify(model, stack_name, material, machine, stages):
    """Simulate MODEL's job and print what comes out, piece by piece; exit 1 if it fails."""
    jobs = _compile(model, stack_name, material, machine, stages)
    failed = False
    for var, (stack, job) in jobs.items():
        outcome = job.verify()
        click.echo(f"{var}: " + str(outcome))
        failed |= not outcome.ok
    sys.exit(EXIT_FAILED_VERIFY if failed else EXIT_OK)


def _report(job, outcome) -> str:
    from ..job.report import report

    return report(job, outcome)
