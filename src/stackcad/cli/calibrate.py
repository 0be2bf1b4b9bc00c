"""``stackcad calibrate``: write the calibration pattern, fit the speed model to measurements.

Registered on the main command by ``cli/__init__.py``. Only click is imported here; build123d,
scipy and matplotlib load inside the commands, so ``stackcad --help`` stays fast. Errors
are StackErrors, which the main command turns into a one-line message and exit code 2.
"""

from __future__ import annotations

from pathlib import Path

import click


@click.group()
def calibrate():
    """Calibrate the speed model: cut a pattern, record what welded, fit a material profile.

    \b
    1. stackcad calibrate pattern -o calibration/     (run it on the laser)
    2. fill in calibration/calibration.measurements.csv
    3. stackcad calibrate fit calibration/calibration.measurements.csv -o my-acrylic.toml --plot fit.png
    4. stackcad build model.py --material my-acrylic.toml

    \b
    Check the machine's unverified facts first (speed, Z direction, pen colours, page):
    stackcad calibrate machine --machine uls-vls4.60 -o check/    (run it; read MACHINE-CHECK.txt)
    stackcad calibrate machine --machine uls-vls4.60 --record max_speed=9.6 ... -o my-vls.toml

    
    Measure what a heal bridges (assumed until measured: docs/process.md):
    stackcad calibrate heal -o heals/    (run it; read HEAL-CALIBRATION.txt)
    stackcad calibrate heal --results heals/heal.measurements.csv -o my-acrylic.toml
    """


@calibrate.command()
@click.option(
    "--sheets", default=6, show_default=True, type=click.IntRange(min=1),
    help="Tallest square, in sheets: weld heights 1..SHEETS are tested on a stack of SHEETS + 1 sheets.",
)
@click.option("--thickness", type=click.FloatRange(min=0, min_open=True), help="Sheet thickness, mm (default: the material's).")
@click.option("--material", default=None, help="Material profile (name or TOML path) whose speed model centres the ladders.")
@click.option("--machine", default=None, help="Machine profile name or TOML path.")
@click.option("--speeds", default=5, show_default=True, type=click.IntRange(min=1), help="Squares (speeds) per height.")
@click.option(
    "--step", default=1.2, show_default=True, type=click.FloatRange(min=1, min_open=True),
    help="Ratio between neighbouring speeds of a ladder.",
)
@click.option(
    "--scale", default=1.0, show_default=True, type=click.FloatRange(min=0, min_open=True),
    help="Move every ladder: 0.7 tries slower speeds, 1.4 faster.",
)
@click.option("--format", "formats", default=None, help="Comma-separated: svg,las,lbrn2,gcode,dxf (default: the machine's).")
@click.option("--name", default="calibration", show_default=True, help="File stem of the job's files.")
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False, path_type=Path), help="Folder to write.")
def pattern(sheets, thickness, material, machine, speeds, step, scale, formats, name, output):
    """Write the calibration pattern: squares 1..SHEETS sheets high, each welded at a ladder of speeds."""
    from ..calibration import INSTRUCTIONS, measurement_file
    from ..calibration import pattern as build

    p = build(
        sheets, thickness, material=material, machine=machine, speeds=speeds, step=step, scale=scale, name=name
    )
    n = len(p.stack.sheets)
    click.echo(
        f"calibration pattern: {n} sheets of {p.thickness:g} mm ({n * p.thickness:g} mm), weld heights 1-{sheets}, "
        f"material {p.material.name}, machine {p.machine.name}"
    )
    for height in p.heights:
        speeds_text = ", ".join(f"{v:.2f}" for v in p.ladder(height))
        click.echo(f"  height {height}: {speeds_text} mm/s (model: {p.squares_at(height)[0].predicted:.2f})")
    click.echo(f"verify: {'ok' if p.job.verify().ok else 'FAILED'}")
    for warning in p.warnings:
        click.echo(f"warning: {warning}", err=True)
    fmts = [f.strip() for f in formats.split(",")] if formats else None
    written = p.save(output, formats=fmts, name=name)
    click.echo(f"wrote {len(written)} files to {output}: read {INSTRUCTIONS}, record results in {measurement_file(name)}")


@calibrate.command()
@click.argument("data", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), help="Write the fitted material profile (TOML).")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), help="Write measured vs fitted speeds (.png, .svg, .pdf).")
@click.option("--thickness", type=float, help="Which measured thickness the profile is for (needed if the data holds several).")
@click.option(
    "--base", default=None,
    help="Profile (name or TOML path) giving the weld depth and every key the fit does not set "
    "(default: the shipped acrylic profile nearest in thickness).",
)
@click.option("--name", default=None, help="The profile's name (default: the output file's stem).")
@click.option("--keep-a", is_flag=True, help="Keep a from the base profile and fit only S_1 and b.")
@click.option("--measured-weld-speeds", is_flag=True, help="Also store the measured speeds per height as weld_speeds.")
@click.option(
    "--max-evaluations", type=click.IntRange(min=1), default=None,
    help="Stop the optimiser after N model evaluations (a fit stopped early fails and writes nothing).",
)
def fit(data, output, plot, thickness, base, name, keep_a, measured_weld_speeds, max_evaluations):
    """Fit S_1, a and b to the measurements in DATA (CSV); print them, write a profile and a plot.

    DATA has the columns thickness_mm, height_sheets, speed_mm_s and (optional) notes; see
    docs/calibration.md. Nothing is written unless the fit succeeds.
    """
    from ..calibration import CalibrationError, read_measurements
    from ..calibration import fit as run_fit
    from ..calibration.result import figure_bytes, write_all

    measurements = read_measurements(data)
    if output is not None and thickness is None and len(measurements.thicknesses) > 1:
        listed = ", ".join(f"{t:g}" for t in measurements.thicknesses)
        raise CalibrationError(
            f"{data} holds {listed} mm sheets and a profile is for one: add --thickness (one of {listed}); "
            f"the fit itself uses them all"
        )
    result = run_fit(measurements, base=base, fit_a=False if keep_a else None, max_evaluations=max_evaluations)
    click.echo(result.summary())
    files: dict[Path, bytes] = {}
    if output is not None:
        text = result.profile_text(output, thickness, name=name, base=base, measured_weld_speeds=measured_weld_speeds)
        files[output] = text.encode("utf-8")
    if plot is not None:
        files[plot] = figure_bytes(result.figure(), plot.suffix)
    write_all(files)
    if output is not None:
        click.echo(f"wrote {output}: compile with --material {output}")
    if plot is not None:
        click.echo(f"wrote {plot}")


@calibrate.command()
@click.option("--machine", default=None, help="Machine profile name or TOML path (default: the default machine).")
@click.option("--material", default=None, help="Material profile of the sheet (name or TOML path).")
@click.option("--format", "formats", default=None, help="Comma-separated: svg,las,lbrn2,gcode,dxf (default: the machine's).")
@click.option(
    "--record", "records", multiple=True, metavar="FACT=RESULT",
    help="A result of the check (max_speed=SECONDS, z_direction=ok|wrong, pen_colors=ok|wrong, page_axes=ok|turned): "
    "writes the profile with it recorded to -o instead of the job.",
)
@click.option("--force", is_flag=True, help="Write into a folder holding files stackcad did not write.")
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Folder for the check job; with --record, the profile (.toml) to write.")
def machine(machine, material, formats, records, force, output):
    """Write the machine check job (a few lines and squares on one sheet), or record its results.

    The job settles what no public source does (docs/formats.md): the head speed of 100 %,
    the Z direction of a defocus, the pen colours and the page orientation. MACHINE-CHECK.txt
    says what to look for and the --record command to run afterwards.
    """
    from ..calibration.data import CalibrationError
    from ..calibration.machine_check import CHECK_FILE, machine_check, record
    from ..calibration.result import write_all

    if records:
        results = {}
        for item in records:
            fact, sep, result = item.partition("=")
            if not sep:
                raise CalibrationError(f"--record {item}: write FACT=RESULT, e.g. --record max_speed=9.8")
            results[fact.strip()] = result
        text = record(machine, results, material)
        write_all({output: text.encode("utf-8")})
        click.echo(f"wrote {output}: use --machine {output} from now on")
        return
    check = machine_check(machine, material)
    fmts = [f.strip() for f in formats.split(",")] if formats else None
    written = check.save(output, formats=fmts, force=force)
    left = ", ".join(check.machine.unverified) or "nothing"
    click.echo(f"machine check for {check.machine.name}: wrote {len(written)} files to {output}; "
               f"read {CHECK_FILE} (unverified: {left})")


@calibrate.command()
@click.option("--material", default=None, help="Material profile (name or TOML path) the heals are for; with --results, the profile to copy.")
@click.option("--machine", default=None, help="Machine profile name or TOML path (default: the default machine).")
@click.option("--format", "formats", default=None, help="Comma-separated: svg,las,lbrn2,gcode,dxf (default: the machine's).")
@click.option("--results", type=click.Path(dir_okay=False, exists=True, path_type=Path),
              help="The filled-in heal.measurements.csv: write the profile with the measured figures to -o instead of the job.")
@click.option("--force", is_flag=True, help="Write into a folder holding files stackcad did not write.")
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Folder for the calibration job; with --results, the profile (.toml) to write.")
def heal(material, machine, formats, results, force, output):
    """Write the heal calibration job, or fit heal_max_gap and heal_keepout_below from its results.

    \b
    The two heal figures docs/process.md marks as assumptions: the widest gap a heal bridges
    (healed squares with gaps of 1, 1.5 and 2 kerfs, the paper's heal specimen) and how near
    the defocused pass may come to a loose part below (tabs under healed edges).
    HEAL-CALIBRATION.txt says what to look for and the --results command to run afterwards.
    """
    from ..calibration.heal import INSTRUCTIONS, heal_calibration, heal_profile
    from ..calibration.result import write_all

    if results is not None:
        write_all({output: heal_profile(results, material).encode("utf-8")})
        click.echo(f"wrote {output}: compile with --material {output}")
        return
    cal = heal_calibration(material, machine)
    fmts = [f.strip() for f in formats.split(",")] if formats else None
    written = cal.save(output, formats=fmts, force=force)
    click.echo(f"heal calibration for {cal.material.name}: wrote {len(written)} files to {output}; read {INSTRUCTIONS}")
