"""Calibration: the pattern job, the measurement file, the fit, the profile it writes, the CLI.

Synthetic measurements come from stackcad.machine.speed with known parameters; the tolerances
each test states follow from the scatter it adds (2 % log-normal, about what a fine
ladder and careful prying give).
"""

from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stackcad import Job
from stackcad.calibration import (
    INSTRUCTIONS,
    CalibrationError,
    MeasurementError,
    fit,
    measurement_file,
    pattern,
    read_measurements,
)
from stackcad.cli import EXIT_ERROR, main
from stackcad.errors import PlanError, StackError
from stackcad.export.units import effective_speed
from stackcad.job.pens import SPEED_OVERRIDES, pen_plan
from stackcad.machine.profiles import load_machine, load_material
from stackcad.machine.speed import SpeedModel, uniform_speed

DATA = Path(__file__).parent / "data"
S1 = {2.0: 42.0, 3.0: 29.0, 5.0: 17.5}  # the truth behind the synthetic data (tests/data too)
A, B, DEPTH = -0.03, 0.88, 0.3


def synthetic(thicknesses=(2.0, 3.0, 5.0), heights=range(1, 7), noise=0.0, seed=0, s1=S1, a=A, b=B):
    """(thickness, height, speed) rows from the speed model, with log-normal scatter ``noise``."""
    rng = np.random.default_rng(seed)
    return [
        (t, n, float(uniform_speed(n + DEPTH, t, s1[t], a, b)) * math.exp(rng.normal(0.0, noise) if noise else 0.0))
        for t in thicknesses
        for n in heights
    ]


# -- the fit --------------------------------------------------------------------------


def test_noiseless_measurements_give_back_the_parameters():
    result = fit(synthetic())
    assert result.a_fitted and result.dof == 18 - 5
    assert result.a == pytest.approx(A, abs=1e-7) and result.b == pytest.approx(B, abs=1e-7)
    assert result.s1 == pytest.approx(S1, rel=1e-6)
    assert max(abs(r.percent) for r in result.residuals) < 1e-4


def test_noisy_measurements_are_recovered_within_tolerance():
    """2 % scatter on 18 points: S_1 within 3 %, a within 0.005 per mm, b within 0.015, and
    each within 4 of its own standard errors."""
    result = fit(synthetic(noise=0.02, seed=7))
    err = result.stderr
    assert abs(result.a - A) < 0.005 and abs(result.a - A) < 4 * err["a"]
    assert abs(result.b - B) < 0.015 and abs(result.b - B) < 4 * err["b"]
    for t, s1 in S1.items():
        assert result.s1[t] == pytest.approx(s1, rel=0.03)
        assert abs(result.s1[t] - s1) < 4 * err[f"s1[{t:g}]"]
    assert result.rms == pytest.approx(0.02, rel=0.5)  # the residuals show the scatter put in


def test_standard_errors_match_the_scatter_of_repeated_fits():
    """Over 300 synthetic calibrations the truth lies within 2 standard errors about 93 % of the time
    (Student t with 13 degrees of freedom); the bounds allow for the sampling spread."""
    inside = {"a": 0, "b": 0, "s1[3]": 0}
    runs = 300
    for seed in range(runs):
        result = fit(synthetic(noise=0.02, seed=seed))
        truth = {"a": A, "b": B, "s1[3]": S1[3.0]}
        for name in inside:
            inside[name] += abs(result.params[name] - truth[name]) < 2 * result.stderr[name]
    for name, count in inside.items():
        assert 0.86 <= count / runs <= 0.98, (name, count)


def test_one_thickness_fits_the_exponent_and_keeps_a():
    rows = synthetic(thicknesses=(3.0,), noise=0.01, seed=3)
    result = fit(rows)
    base = load_material("acrylic-3mm")
    assert not result.a_fitted and result.a == base.speed.a and result.names == ("s1[3]", "b")
    assert result.stderr["a"] == 0.0
    assert result.exponent(3.0) == pytest.approx(A * 3 + B, abs=0.005)  # what one thickness determines
    assert result.s1[3.0] == pytest.approx(S1[3.0], rel=0.02)
    assert any("kept from acrylic-3mm" in w and "only the exponent" in w for w in result.warnings)
    assert "kept from acrylic-3mm, not fitted" in result.summary()
    with pytest.raises(CalibrationError, match="a and b cannot be separated"):
        fit(rows, fit_a=True)


def test_the_fit_evaluates_the_speed_model_compile_uses():
    result = fit(synthetic(noise=0.02, seed=1))
    model = result.speed_model(3.0)
    for n in range(1, 7):
        compiled = model.weld([3.0] * n, 3.0, DEPTH)  # what pens.py asks for a weld at height n
        assert result.predict(3.0, n) == pytest.approx(compiled, rel=1e-12)
        row = next(r for r in result.residuals if r.thickness == 3.0 and r.height == n)
        assert row.predicted == pytest.approx(compiled, rel=1e-12)


def test_the_summary_prints_parameters_with_errors_and_every_residual():
    result = fit(DATA / "calibration-acrylic.csv")
    text = result.summary()
    for name in ("s1[2]", "s1[3]", "s1[5]", "a", "b"):
        assert any(line.strip().startswith(f"{name} ") and "+-" in line for line in text.splitlines()), name
    lines = {m.line for m in result.measurements}
    assert lines == set(range(5, 23))  # three comment lines and a header come first
    table = text.split("Residuals")[1].splitlines()[2:]
    assert [int(row.split()[0]) for row in table] == sorted(lines)


# -- the measurement file -------------------------------------------------------------


def test_the_measurement_file_reads_with_its_line_numbers(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text(
        "# comment\n\nnotes,speed_mm_s,height_sheets,thickness_mm\n"
        '"cool, slow",20.5,1,3\n,,2,3\nbubbles,12,2,3\n',
        encoding="utf-8",
    )
    ms = read_measurements(path)
    assert [(m.line, m.thickness, m.height, m.speed, m.notes) for m in ms] == [
        (4, 3.0, 1, 20.5, "cool, slow"),
        (6, 3.0, 2, 12.0, "bubbles"),
    ]
    assert ms.skipped == (5,)  # a height left without a speed is reported, not fitted
    assert any("line" in w and "5" in w for w in fit(ms).warnings)


HEADER = "thickness_mm,height_sheets,speed_mm_s,notes\n"


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("thickness_mm,height_sheets,notes\n3,1,x\n", 1, "missing column speed_mm_s"),
        ("thickness_mm;height_sheets;speed_mm_s\n", 1, "use commas"),
        ("thickness,height_sheets,speed_mm_s\n", 1, "unknown column 'thickness'"),
        (HEADER + "3,1,20\n3,2,fast\n", 3, "speed_mm_s is 'fast', not a number"),
        (HEADER + "3,1,20\n3,2,-12\n", 3, "speed_mm_s is -12"),
        (HEADER + "3,1,0\n", 2, "speed_mm_s is 0"),
        (HEADER + "3,1,0.9\n", 2, "fixed point"),
        (HEADER + "3,1,nan\n", 2, "speed_mm_s is 'nan'"),
        (HEADER + "0,1,20\n", 2, "thickness_mm is 0"),
        (HEADER + ",1,20\n", 2, "thickness_mm is empty"),
        (HEADER + "3,2.5,20\n", 2, "whole number"),
        (HEADER + "3,1,20,a,b\n", 2, "5 fields"),
    ],
)
def test_bad_measurements_name_the_line_and_the_fix(tmp_path, text, line, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MeasurementError, match=fragment) as info:
        read_measurements(path)
    assert info.value.line == line and f"line {line}:" in str(info.value)
    assert isinstance(info.value, StackError)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("", "empty"),
        (HEADER + "3,1,\n3,2,\n", "no measurements"),
    ],
)
def test_files_without_measurements_say_so(tmp_path, text, fragment):
    path = tmp_path / "m.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MeasurementError, match=fragment):
        read_measurements(path)


def test_too_few_measurements_for_the_parameters():
    with pytest.raises(CalibrationError, match=r"1 measurements .* cannot determine 2 parameters \(s1\[3\], b\)"):
        fit([(3, 1, 20.0)])
    with pytest.raises(CalibrationError, match="all at height 2: S_1 and the exponent"):
        fit([(3, 2, 12.0), (3, 2, 12.5), (3, 2, 11.8)])
    with pytest.raises(CalibrationError, match=r"lines 8, 9\) are all at height 1"):  # 5 mm: one height only
        fit(synthetic(thicknesses=(3.0,)) + [(5.0, 1, 13.0), (5.0, 1, 13.2)])


def test_as_many_points_as_parameters_fits_without_errors():
    result = fit(synthetic(thicknesses=(2.0, 5.0), heights=(1, 4)))
    assert result.dof == 0 and math.isnan(result.stderr["a"])
    assert result.a == pytest.approx(A, abs=1e-6)
    assert any("errors are unknown" in w for w in result.warnings)


def test_a_fit_that_stops_early_does_not_converge():
    with pytest.raises(CalibrationError, match="did not converge after 1 model evaluations"):
        fit(synthetic(noise=0.02), max_evaluations=1)


def test_speeds_that_rise_with_height_are_refused():
    rising = [(3.0, n, 5.0 * n) for n in range(1, 5)]
    with pytest.raises(CalibrationError, match=r"speeds must fall with height.*lines 2, 3, 4, 5"):
        fit(rising)


# -- the profile it writes ------------------------------------------------------------


def test_the_profile_loads_back_with_the_fitted_model(tmp_path):
    result = fit(DATA / "calibration-acrylic.csv")
    path = result.to_profile(tmp_path / "my-acrylic.toml", thickness=5)
    m = load_material(path)
    assert m.name == "my-acrylic" and m.calibrated and m.thickness == 5.0
    assert m.speed == SpeedModel(result.s1[5.0], result.a, result.b, 5.0)
    assert m.weld_depth == result.weld_depth
    base = load_material("acrylic-5mm")  # the shipped profile nearest 5 mm gives the other keys
    assert (m.kerf, m.heal, m.air, m.release_offset) == (base.kerf, base.heal, base.air, base.release_offset)
    text = path.read_text(encoding="utf-8")
    assert "# Residuals" in text and "s1[5]" in text  # the fit report travels in comments
    assert [p.name for p in tmp_path.iterdir()] == ["my-acrylic.toml"]  # no temporary file left


def test_a_profile_needs_its_thickness_when_the_data_holds_several(tmp_path):
    result = fit(DATA / "calibration-acrylic.csv")
    with pytest.raises(CalibrationError, match="say which thickness"):
        result.to_profile(tmp_path / "x.toml")
    with pytest.raises(CalibrationError, match="no measurements at 4 mm"):
        result.to_profile(tmp_path / "x.toml", thickness=4)
    assert not list(tmp_path.iterdir())


def test_measured_weld_speeds_go_into_the_profile_on_request(tmp_path):
    rows = synthetic(thicknesses=(3.0,), heights=(1, 2, 4), noise=0.02, seed=4) + [(3.0, 1, 23.5)]
    result = fit(rows)
    m = load_material(result.to_profile(tmp_path / "m.toml", measured_weld_speeds=True))
    first = [v for t, n, v in rows if n == 1]
    assert m.speed.weld_speeds == pytest.approx((math.sqrt(first[0] * first[1]), rows[1][2]))  # 1, 2; no 3


def small_stack():
    """Three 3 mm sheets: a two-sheet plate with a square on top (welds at heights 1 and 2)."""
    import build123d as bd

    from stackcad import Stack

    stack = Stack(sheets=3, thickness=3.0, size=(60, 40), name="plate")
    stack.extrude(bd.Pos(30, 20) * bd.Rectangle(40, 20), sheets=(0, 1), name="plate")
    stack.extrude(bd.Pos(30, 20) * bd.Rectangle(20, 10), sheets=2, name="top")
    return stack


def test_the_profile_changes_the_compiled_pens_as_the_model_predicts(tmp_path):
    result = fit(DATA / "calibration-3mm.csv")
    path = result.to_profile(tmp_path / "my-acrylic.toml")
    stack = small_stack()
    machine = load_machine("lightburn-co2")
    default = {p.label: p.speed for s in pen_plan(stack.compile(), machine, load_material("default")) for p in s.pens}
    job = stack.compile(material=str(path))
    fitted = {p.label: p for s in pen_plan(job, machine, load_material(path)) for p in s.pens}
    assert set(fitted) == set(default)
    welds = [p for p in fitted.values() if p.kind == "weld"]
    assert welds
    for pen in welds:
        height = len(pen.sheets)
        assert pen.speed == pytest.approx(result.predict(3.0, height), rel=1e-12)
        assert pen.speed != pytest.approx(default[pen.label], rel=1e-3)
    for pen in fitted.values():
        if pen.kind in ("cut", "release"):
            n = len(pen.sheets)
            assert pen.speed == pytest.approx(float(uniform_speed(n, 3.0, result.s1[3.0], result.a, result.b)))


def test_a_job_compiled_with_a_profile_file_saves_without_naming_it_again(tmp_path):
    path = fit(DATA / "calibration-3mm.csv").to_profile(tmp_path / "my-acrylic.toml")
    job = small_stack().compile(material=str(path), machine="lightburn-co2")
    assert job.material == str(path.resolve())
    written = job.save(tmp_path / "out")
    assert any(p.suffix == ".lbrn2" for p in written)


def test_the_plot_is_written_whole_or_not_at_all(tmp_path):
    result = fit(DATA / "calibration-acrylic.csv")
    fig = result.plot(tmp_path / "fit.png")
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    top, bottom = fig.axes
    assert len(top.lines) == 2 * len(result.s1)  # a fitted curve and the measured points per thickness
    with pytest.raises(CalibrationError, match=r"\.png, \.svg or \.pdf"):
        result.plot(tmp_path / "fit.jpg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit.png"]


# -- the pattern ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def lightburn_pattern():
    """Heights 1..3, three speeds each, for a LightBurn machine (speeds in mm/s)."""
    return pattern(sheets=3, thickness=3, machine="lightburn-co2", speeds=3, step=1.25)


def test_the_pattern_is_a_job_that_verifies(lightburn_pattern):
    p = lightburn_pattern
    assert p.job.verify().ok
    assert len(p.stack.sheets) == 4 and p.heights == [1, 2, 3]
    assert len(p.squares) == 9 and len(p.job.stages) == 1
    spans = {part.name: (part.lo, part.hi) for part in p.stack.parts}
    for sq in p.squares:
        assert spans[sq.name] == (3 - sq.height + 1, 3)  # a column of the top `height` sheets
        assert spans[f"{sq.name}-base"] == (sq.base_sheet, sq.base_sheet) and sq.base_sheet == 3 - sq.height
        assert p.stack.body_of(sq.name).parts == (sq.name, f"{sq.name}-base")


def test_each_ladder_is_centred_on_the_model_prediction(lightburn_pattern):
    material = load_material("acrylic-3mm")
    for n in lightburn_pattern.heights:
        predicted = material.speed.weld([3.0] * n, 3.0, 0.3)
        slow, mid, fast = lightburn_pattern.ladder(n)
        assert mid == round(predicted, 2)
        assert (mid / slow, fast / mid) == pytest.approx((1.25, 1.25), rel=0.01)


def pens_by_op(sets):
    return {path.op: pen for s in sets for pen in s.pens for path in pen.paths}


def test_each_square_is_welded_at_its_height_and_speed(lightburn_pattern):
    p = lightburn_pattern
    by_op = pens_by_op(p.pen_sets())
    for sq in p.squares:
        pen = by_op[sq.op]
        assert pen.kind == "weld" and len(pen.sheets) == sq.height and pen.sheets[0] == sq.base_sheet + 1
        assert pen.speed == sq.speed and f"at {sq.speed:g} mm/s" in pen.label
    # every other op keeps the speed model
    material = load_material("acrylic-3mm")
    for op_id, pen in by_op.items():
        if pen.kind in ("cut", "release"):
            assert pen.speed == pytest.approx(material.speed.cut([3.0] * len(pen.sheets)))


def test_the_exported_files_carry_each_square_speed(lightburn_pattern, tmp_path):
    p = lightburn_pattern
    written = {path.name for path in p.save(tmp_path)}
    assert {INSTRUCTIONS, measurement_file("calibration"), "job.json", "README.txt"} <= written
    # job.json: the pens as exported, and the job read back gives the same pens
    data = json.loads((tmp_path / "job.json").read_text(encoding="utf-8"))
    exported = {op: pen["speed"] for s in data["extras"]["pens"] for pen in s["pens"] for op in pen["ops"]}
    again = pens_by_op(pen_plan(Job.from_json(tmp_path / "job.json"), p.machine, p.material))
    for sq in p.squares:
        assert exported[sq.op] == pytest.approx(sq.speed) and again[sq.op].speed == sq.speed
    # LightBurn: one layer per speed, its CutSetting speed in mm/s; the settings tables agree
    layers, table = {}, {}
    for lbrn in sorted(tmp_path.glob("*.lbrn2")):
        for cs in ET.parse(lbrn).getroot().iter("CutSetting"):
            layers[cs.find("name").get("Value")] = float(cs.find("speed").get("Value"))
    for settings in sorted(tmp_path.glob("*.settings.csv")):
        for row in csv.DictReader(io.StringIO(settings.read_text(encoding="utf-8"))):
            table[row["operation"]] = float(row["speed mm/s"])
    by_op = pens_by_op(p.pen_sets())
    for sq in p.squares:
        pen = by_op[sq.op]
        assert layers[pen.name] == pytest.approx(sq.speed) and table[pen.label] == pytest.approx(sq.speed)


def test_the_instructions_say_how_to_run_judge_and_record(lightburn_pattern):
    text = lightburn_pattern.instructions()
    assert "Lay **4 sheets**" in text and "cannot be pried off" in text
    assert "fastest speed that still welded" in text and measurement_file("calibration") in text
    for sq in lightburn_pattern.squares:
        assert f"| {sq.name} | {sq.height} | {sq.speed:.2f} |" in text
    rows = list(csv.reader(line for line in lightburn_pattern.template().splitlines() if not line.startswith("#")))
    assert rows[0] == ["thickness_mm", "height_sheets", "speed_mm_s", "notes"]
    assert [r[:3] for r in rows[1:]] == [["3", "1", ""], ["3", "2", ""], ["3", "3", ""]]


def test_saving_again_keeps_the_recorded_measurements(lightburn_pattern, tmp_path):
    lightburn_pattern.save(tmp_path)
    mine = tmp_path / measurement_file("calibration")
    mine.write_text(HEADER + "3,1,20\n3,2,11\n", encoding="utf-8")
    written = lightburn_pattern.save(tmp_path)
    assert mine not in written and mine.read_text(encoding="utf-8") == HEADER + "3,1,20\n3,2,11\n"


def test_a_percent_speed_machine_gets_speeds_it_can_run(tmp_path):
    p = pattern(sheets=2, thickness=3, machine="uls-vls3.50", speeds=3, step=1.3)
    machine = load_machine("uls-vls3.50")
    for sq in p.squares:
        assert sq.speed == effective_speed(sq.speed, machine.max_speed)  # a whole 0.1 % step
    assert all(len(set(p.ladder(n))) == len(p.ladder(n)) for n in p.heights)  # no speed twice
    p.save(tmp_path)
    for pen_set in p.pen_sets():  # the .las of each set holds its pens' speeds in 0.1 % steps
        las = (tmp_path / f"calibration.stage1.set{pen_set.number}.las").read_text()
        line = next(x for x in las.splitlines() if x.startswith("PenSpeedsCips="))
        per_mille = [int(v) for v in line.split("=")[1].split()]
        for pen in pen_set.pens:
            assert per_mille[pen.index] == round(pen.speed / machine.max_speed * 1000)
    squares = {sq.op: sq for sq in p.squares}
    for pen_set in p.pen_sets():
        for pen in pen_set.pens:
            for path in pen.paths:
                if path.op in squares:
                    assert pen.speed == squares[path.op].speed


@pytest.mark.parametrize(
    "options, fragment",
    [
        ({"step": 1.0}, "ratio between neighbouring speeds"),
        ({"base": 12.0}, "at least 4 mm wider"),
        ({"sheets": 0}, "whole number"),
        ({"speeds": 2.5}, "whole number"),
    ],
)
def test_a_pattern_that_cannot_be_made_says_why(options, fragment):
    with pytest.raises(CalibrationError, match=fragment):
        pattern(**{"sheets": 2, **options})


def test_speed_overrides_are_checked(lightburn_pattern):
    p = lightburn_pattern
    job = Job.from_dict(p.job.to_dict())
    for bad, fragment in [({"9999": 5.0}, "does not have"), ({str(p.squares[0].op): -1}, "positive"), ([], "must map")]:
        job.extras[SPEED_OVERRIDES] = bad
        with pytest.raises(PlanError, match=fragment):
            pen_plan(job, p.machine, p.material)


# -- the command line -----------------------------------------------------------------


def run(*args):
    return CliRunner().invoke(main, ["calibrate", *map(str, args)])


def test_cli_pattern_writes_the_job_and_the_instructions(tmp_path):
    out = tmp_path / "cal"
    result = run("pattern", "--sheets", 2, "--thickness", 3, "--speeds", 3, "--machine", "lightburn-co2", "-o", out)
    assert result.exit_code == 0, result.output
    assert "verify: ok" in result.output and "height 2:" in result.output
    names = {p.name for p in out.iterdir()}
    assert {INSTRUCTIONS, "calibration.measurements.csv", "job.json", "README.txt"} <= names
    assert any(n.endswith(".lbrn2") for n in names)


def test_cli_pattern_refuses_bad_options(tmp_path):
    for args in (["--step", 0.9], ["--sheets", 0], ["--thickness", "thick"]):
        result = run("pattern", *args, "-o", tmp_path / "cal")
        assert result.exit_code == EXIT_ERROR and f"Invalid value for '{args[0]}'" in result.output
        assert "internal error" not in result.output
    assert not (tmp_path / "cal").exists()


def test_cli_fit_prints_the_fit_and_writes_profile_and_plot(tmp_path):
    profile, plot = tmp_path / "my-acrylic.toml", tmp_path / "fit.png"
    result = run("fit", DATA / "calibration-acrylic.csv", "-o", profile, "--plot", plot, "--thickness", 3)
    assert result.exit_code == 0, result.output
    for name in ("s1[2]", "s1[3]", "s1[5]", "a ", "b "):
        assert name in result.output
    assert "+-" in result.output and result.output.count(" %") >= 18  # a residual per measurement
    assert load_material(profile).speed.thickness == 3.0 and plot.read_bytes()[:4] == b"\x89PNG"


def test_cli_fit_of_one_thickness_says_which_parameter_it_kept(tmp_path):
    result = run("fit", DATA / "calibration-3mm.csv", "-o", tmp_path / "p.toml")
    assert result.exit_code == 0, result.output
    assert "kept from acrylic-3mm" in result.output and "only the exponent" in result.output
    result = run("fit", DATA / "calibration-3mm.csv", "--keep-a", "--base", "acrylic-2mm", "-o", tmp_path / "q.toml")
    assert result.exit_code == 0 and load_material(tmp_path / "q.toml").kerf == load_material("acrylic-2mm").kerf


@pytest.mark.parametrize(
    "source, extra, fragment",
    [
        (DATA / "calibration-bad-speed.csv", [], "line 8: speed_mm_s is -4.7"),
        ("missing-column", [], "line 1: missing column height_sheets"),
        ("not-a-number", [], "line 3: speed_mm_s is '12,5'"),
        (DATA / "calibration-3mm.csv", ["--max-evaluations", "1"], "did not converge"),
        (DATA / "calibration-acrylic.csv", [], "add --thickness"),
    ],
)
def test_cli_fit_bad_input_exits_2_and_writes_nothing(tmp_path, source, extra, fragment):
    texts = {
        "missing-column": "thickness_mm,speed_mm_s\n3,20\n",
        "not-a-number": 'thickness_mm,height_sheets,speed_mm_s\n3,1,20\n3,2,"12,5"\n',
    }
    if isinstance(source, str):
        path = tmp_path / f"{source}.csv"
        path.write_text(texts[source], encoding="utf-8")
        source = path
    out = tmp_path / "out"
    out.mkdir()
    result = run("fit", source, "-o", out / "p.toml", "--plot", out / "fit.png", *extra)
    assert result.exit_code == EXIT_ERROR, result.output
    assert fragment in result.output
    assert not list(out.iterdir())  # no profile, no plot, no temporary file


# -- profile writer and import cost -----------------------------------------------------


@pytest.mark.parametrize("name", ["acrylic-2mm", "acrylic-3mm", "acrylic-5mm"])
def test_a_written_profile_reads_back_equal(tmp_path, name):
    import dataclasses

    from stackcad.machine.profiles import materials
    from stackcad.machine.profiles.writer import material_toml

    assert name in materials()
    original = load_material(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(material_toml(original, header=["a comment", 'with "quotes" and \\ backslash']), encoding="utf-8")
    assert dataclasses.replace(load_material(path), source=original.source) == original


def test_importing_calibration_and_the_cli_stays_light():
    import subprocess
    import sys

    code = (
        "import sys, stackcad.calibration, stackcad.cli; "
        "print([m for m in ('scipy', 'matplotlib', 'build123d', 'shapely') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
