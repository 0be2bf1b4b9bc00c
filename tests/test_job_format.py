"""job.json is read against its documented schema (docs/job.schema.json): every job stackcad
writes validates, and a broken file is a JobFormatError naming the key path and what is
wrong, never a raw KeyError, TypeError or GEOS exception (issue 13, item 4)."""

from __future__ import annotations

import copy
import json
import math
import random
from pathlib import Path

import jsonschema
import pytest
from conftest import EXAMPLES, example
from test_export_jobs import demo_job, many_settings_job, two_stage_job

from stackcad.errors import JobFormatError, StackError
from stackcad.job.job import Job
from stackcad.job.schema import check_job

SCHEMA = json.loads((Path(__file__).resolve().parents[1] / "docs" / "job.schema.json").read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def schema_accepts(d) -> bool:
    return VALIDATOR.is_valid(d)


@pytest.fixture(scope="module")
def scissors_doc(tmp_path_factory) -> dict:
    job = example("scissors").job
    folder = tmp_path_factory.mktemp("scissors")
    job.save(folder)
    return json.loads((folder / "job.json").read_text())


def test_the_schema_is_a_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.py")))
def test_every_example_job_validates_and_reads_back(tmp_path, name):
    job = example(name).job
    job.save(tmp_path)
    doc = json.loads((tmp_path / "job.json").read_text())
    errors = [f"{'/'.join(map(str, e.path))}: {e.message}" for e in VALIDATOR.iter_errors(doc)]
    assert not errors, errors[:5]
    again = Job.from_json(tmp_path / "job.json")
    assert again.to_json() == Job.from_dict(doc).to_json()
    assert again.verify().ok


def test_the_test_jobs_and_a_calibration_job_validate(tmp_path):
    from stackcad import calibration

    jobs = [demo_job(), two_stage_job(), many_settings_job(), calibration.pattern(sheets=2, thickness=3, speeds=2).job]
    for job in jobs:
        doc = json.loads(job.to_json())
        assert schema_accepts(doc), [e.message for e in VALIDATOR.iter_errors(doc)][:3]
        check_job(doc)


def test_a_version_1_file_written_before_the_optional_keys_loads(scissors_doc):
    old = copy.deepcopy(scissors_doc)
    for key in ("units", "version", "process", "provenance", "extras", "material", "machine"):
        old.pop(key, None)
    for s in old["sheets"]:
        s.pop("z")
    for st in old["stages"]:
        for key in ("focus", "remove", "steps", "out", "instructions", "reason"):
            st.pop(key, None)
    for op in old["ops"]:
        op.pop("note")
    for r in old["regions"]:
        if not r["holes"]:
            r.pop("holes")
    assert schema_accepts(old)
    job = Job.from_dict(old)
    assert [m.z for m in job.sheet_maps] == [0.0, 2.8, 5.6] and job.verify().ok


# -- what a broken file gets ---------------------------------------------------------------
def _set(path: str, value):
    """A mutation setting the value at ``path`` (``ops.3.points.1.0``; ``-`` deletes)."""

    def apply(doc):
        *keys, last = [int(k) if k.lstrip("-").isdigit() else k for k in path.split(".")]
        node = doc
        for k in keys:
            node = node[k]
        if value == "-":
            del node[last]
        else:
            node[last] = value
        return doc

    return apply


NAN, INF = math.nan, math.inf
BROKEN = [  # (mutation, what the message says, whether the schema alone sees it)
    (_set("ops", "-"), "job.json: ops is missing", True),
    (_set("ops.3.points", "-"), "ops[3].points is missing", True),
    (_set("work_area.width", "-"), "work_area.width is missing", True),
    (_set("ops.2.points", "abc"), "ops[2].points must be an array, got the string 'abc'", True),
    (_set("ops.2.points.1", [1.0]), "ops[2].points[1] must be an [x, y] point, got 1 numbers", True),
    (_set("ops.1.points.3.0", NAN), "ops[1].points[3][0] must be a finite number, got nan", False),  # not JSON
    (_set("ops.1.points.0.1", INF), "ops[1].points[0][1] must be a finite number, got inf", True),
    (_set("ops.1.points.0.1", 1e300), "ops[1].points[0][1] must be a number at least -1e+06 and at most 1e+06", True),
    (_set("regions.2.exterior.1.0", NAN), "regions[2].exterior[1][0] must be a finite number, got nan", False),
    (_set("regions.0.exterior", [[0, 0], [1, 1]]), "regions[0].exterior must hold at least 3 items, got 2", True),
    (_set("regions.0.label", "ghost"), "regions[0].label is 'ghost', which is no body of the job", False),
    (_set("regions.0.sheet", 7), "regions[0].sheet is 7, but there is no sheet 7 (there are sheets 0..2)", False),
    (_set("sheets.1.thickness", 0), "sheets[1].thickness must be a number above 0", True),
    (_set("sheets.1.thickness", -3), "sheets[1].thickness must be a number above 0", True),
    (_set("sheets.1.thickness", "3"), "sheets[1].thickness must be a number, got the string '3'", True),
    (_set("sheets.2.index", 5), "sheets[2].index is 5: sheets are listed bottom first", False),
    (_set("work_area.height", INF), "work_area.height must be a finite number, got inf", True),
    (_set("ops.0.sheet", 9), "ops[0].sheet is 9, but there is no sheet 9", False),
    (_set("ops.0.stage", 4), "ops[0].stage is 4, but there is no stage 4 (there are stages 0..1)", False),
    (_set("ops.0.kind", "engrave"), "ops[0].kind must be one of 'cut', 'weld', 'release', 'heal', got 'engrave'", True),
    (_set("ops.0.side", "up"), "ops[0].side must be one of 'left', 'right', got 'up'", True),
    (_set("ops.0.id", True), "ops[0].id must be a whole number, got true", True),
    (_set("ops.0.id", 2.5), "ops[0].id must be a whole number, got 2.5", True),
    (_set("ops.1.id", 0), "ops[1].id is 0 twice", False),
    (_set("ops.4.parent", 99), "ops[4].parent is 99, but there is no op 99", False),
    (_set("ops.0.declared_severs", [0, 8]), "ops[0].declared_severs[1] is 8, but there is no sheet 8", False),
    (_set("ops.0.closed", "yes"), "ops[0].closed must be true or false", True),
    (_set("stages.0.sheets", [0, 2]), "stages[0].sheets must be the sheets 0..top in order, got [0, 2]", False),
    (_set("stages.0.focus", NAN), "stages[0].focus must be a finite number, got nan", False),
    (_set("stages.0.steps.0.sheet", "-"), "stages[0].steps[0].sheet is missing", True),
    (_set("stages.0.steps.0.on", "floor"), "stages[0].steps[0].on must be one of 'bed', 'top'", True),
    (_set("stages", []), "stages must hold at least 1 item, got 0", True),
    (_set("bodies.0.parts", 3), "bodies[0].parts must be an array, got 3", True),
    (_set("process.kerf", -0.2), "process.kerf must be a number at least 0", True),
    (_set("process.weld_depth", 3), "process.weld_depth must be a number above 0 and at most 1", True),
    (_set("extras.time.seconds", INF), "extras.time.seconds must be a finite number, got inf", False),
    (_set("version", 2), "job.json version 2 is newer than this stackcad reads (1): upgrade stackcad", True),
    (_set("format", "svg"), "not a stackcad job: format is 'svg'", True),
    (_set("units", "inch"), "units must be one of 'mm', got 'inch'", True),
]


@pytest.mark.parametrize(("mutate", "says", "schema_sees"), BROKEN, ids=[b[1][:40] for b in BROKEN])
def test_a_broken_job_names_the_key_and_the_fault(scissors_doc, tmp_path, mutate, says, schema_sees):
    doc = mutate(copy.deepcopy(scissors_doc))
    path = tmp_path / "job.json"
    path.write_text(json.dumps(doc))  # NaN and Infinity as Python's json writes them
    with pytest.raises(JobFormatError) as e:
        Job.from_json(path)
    assert says in str(e.value), str(e.value)
    assert str(e.value).startswith(f"{path}: ")
    with pytest.raises(JobFormatError):
        Job.from_dict(doc)
    if schema_sees:  # the schema says the same; the rest needs the job's own ids and sheets
        assert not schema_accepts(doc)


def test_the_mutated_scissors_is_still_valid_before_mutation(scissors_doc):
    assert schema_accepts(scissors_doc)
    check_job(scissors_doc)


@pytest.mark.parametrize("cut", [10, 1000, -200, -2])
def test_a_truncated_file_says_so(scissors_doc, tmp_path, cut):
    text = json.dumps(scissors_doc, indent=1)
    path = tmp_path / "job.json"
    path.write_text(text[:cut])
    with pytest.raises(JobFormatError, match=r"job.json: not valid JSON at line \d+, column \d+: .*truncated"):
        Job.from_json(path)


def test_files_that_are_not_there_or_not_text(tmp_path):
    with pytest.raises(JobFormatError, match="does not exist"):
        Job.from_json(tmp_path / "missing.json")
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(JobFormatError, match="cannot read"):
        Job.from_json(tmp_path / "bin.json")
    (tmp_path / "arr.json").write_text("[1, 2]")
    with pytest.raises(JobFormatError, match="the file must be an object, got an array"):
        Job.from_json(tmp_path / "arr.json")


BAD_VALUES = [math.nan, math.inf, -1, 0, 1e12, "x", None, True, [], {}]


def _leaves(v, path=()):
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _leaves(x, (*path, k))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from _leaves(x, (*path, i))
    if path:
        yield path


def test_any_value_anywhere_loads_or_is_a_job_format_error():
    """Every key of a small job, replaced by each bad value: from_dict refuses it with a
    JobFormatError or reads a job that simulates; the schema never refuses what it reads."""
    base = json.loads(two_stage_job().to_json())
    rng = random.Random(13)
    paths = [p for p in _leaves(base) if "extras" not in p and "provenance" not in p]
    loaded = 0
    for path in paths:
        for bad in rng.sample(BAD_VALUES, 4):
            doc = copy.deepcopy(base)
            node = doc
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = copy.deepcopy(bad)
            try:
                job = Job.from_dict(doc)
            except JobFormatError:
                continue
            except Exception as e:  # pragma: no cover - the defect this test is for
                pytest.fail(f"{path} = {bad!r}: {type(e).__name__}: {e}")
            loaded += 1
            assert schema_accepts(doc), f"{path} = {bad!r}: read, but the schema refuses it"
            try:
                job.simulate()
            except StackError:
                pass
    assert loaded > 10  # the free-text keys and optional numbers take many values
