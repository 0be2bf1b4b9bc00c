"""The job sheet, index.html: written for every build, self-contained, the same words and
numbers as README.txt and the settings tables, and working in a real browser.

Jobs: the horse (examples/horse.py: two stages, one piece taken out at the break) and the
box with a drawer (tests/test_operator_steps.py: two stages, a healed lid). The browser
tests drive headless Chromium (tests/browser.py); without one they skip, except under CI.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
from conftest import example
from browser import chromium, missing, screenshot
from shapely.geometry import Point, Polygon
from test_operator_steps import drawer_box

from stackcad import Job
from stackcad.export import files
from stackcad.export.drawings import colour_name
from stackcad.job.timing import run_time
from stackcad.machine.profiles import load_machine

ROOT = Path(__file__).resolve().parents[1]
NAMES = ["horse", "box"]


@pytest.fixture(scope="module")
def jobs() -> dict[str, Job]:
    return {"horse": example("horse").job,
            "box": drawer_box().compile()}


@pytest.fixture(scope="module")
def built(jobs, tmp_path_factory) -> dict[str, Path]:
    """Each job saved on its default machine (uls-vls3.50: no per-pen Z): name -> folder."""
    out = {}
    for name, job in jobs.items():
        folder = tmp_path_factory.mktemp(name)
        job.save(folder)
        out[name] = folder
    return out


class Page(HTMLParser):
    """The elements of an HTML page in document order: (tag, attrs, text inside it)."""

    VOID = frozenset({"meta", "img", "input", "br", "hr", "link"})

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.elements: list[tuple[str, dict, list[str]]] = []
        self.open: list[list[str]] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        texts: list[str] = []
        self.elements.append((tag, dict(attrs), texts))
        if tag not in self.VOID:
            self.open.append(texts)

    def handle_endtag(self, tag):
        if tag not in self.VOID and self.open:
            self.open.pop()

    def handle_data(self, data):
        for texts in self.open:
            texts.append(data)

    def all(self, tag: str, **attrs) -> list[tuple[dict, str]]:
        return [(a, "".join(t)) for g, a, t in self.elements
                if g == tag and all(a.get(k.rstrip("_")) == v for k, v in attrs.items())]


def page(folder: Path) -> Page:
    return Page((folder / "index.html").read_text(encoding="utf-8"))


def cells(table_html: str) -> list[list[str]]:
    rows = re.findall(r"<tr>(.*?)</tr>", table_html, flags=re.DOTALL)
    return [[re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", r, flags=re.DOTALL)]
            for r in rows]


# -- written for every build ----------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_every_build_writes_the_sheet_and_its_manifest_lists_it(built, name):
    folder = built[name]
    manifest = json.loads((folder / files.MANIFEST).read_text())
    assert manifest["files"]["index.html"] == files.sha256((folder / "index.html").read_bytes())
    readme = (folder / "README.txt").read_text()
    assert re.search(r"^  index\.html +the job sheet", readme, flags=re.MULTILINE)


def test_the_same_job_gives_the_same_sheet(jobs, tmp_path):
    jobs["box"].save(tmp_path / "a")
    jobs["box"].save(tmp_path / "b")
    assert (tmp_path / "a" / "index.html").read_bytes() == (tmp_path / "b" / "index.html").read_bytes()


@pytest.mark.parametrize("name", NAMES)
def test_the_sheet_is_self_contained_and_every_link_is_a_file_of_the_folder(built, name):
    folder = built[name]
    p = page(folder)
    text = (folder / "index.html").read_text()
    assert not p.all("link") and all("src" not in a for a, _ in p.all("script"))
    assert all(a["src"].startswith("data:image/svg+xml;base64,") for a, _ in p.all("img"))
    assert "http://" not in text.replace("http://www.w3.org/2000/svg", "") and "https://" not in text
    ids = {a["id"] for _, a, _ in p.elements if "id" in a}
    hrefs = [a["href"] for a, _ in p.all("a")]
    local = [h for h in hrefs if not h.startswith("#")]
    assert all(h[1:] in ids for h in hrefs if h.startswith("#"))
    assert local and all((folder / h).is_file() for h in local), [h for h in local if not (folder / h).is_file()]
    written = set(json.loads((folder / files.MANIFEST).read_text())["files"])
    assert written <= set(local)  # every file of the folder is linked (the manifest aside)


# -- stages and sets, in run order, with README.txt's numbers ---------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_every_stage_and_set_appears_in_run_order_with_its_time(jobs, built, name):
    job, p = jobs[name], page(built[name])
    machine = load_machine(job.machine)
    sets = job.pen_plan()
    expected = []
    for number in range(1, len(job.stages) + 1):
        expected.append(f"stage-{number}")
        expected += [f"stage-{number}-set-{s.number}" for s in sets if s.stage_number == number]
    shown = [a["id"] for a, _ in p.all("section") if re.fullmatch(r"stage-\d+(-set-\d+)?", a.get("id", ""))]
    assert shown == expected
    headings = [t for _, t in p.all("h3") if t.startswith("Stage ")]
    for s, heading in zip(sets, headings, strict=True):
        minutes, seconds = divmod(round(run_time(s, machine, bound=False).seconds), 60)
        assert heading.endswith(f"(about {minutes} min {seconds:02d} s)")
        assert f"files {job.name}.stage{s.stage_number}.set{s.number}.*" in heading


@pytest.mark.parametrize("name", NAMES)
def test_pen_tables_say_what_the_settings_csv_says(jobs, built, name):
    text = (built[name] / "index.html").read_text()
    tables = re.findall(r'<table class="pens">(.*?)</table>', text, flags=re.DOTALL)
    sets = jobs[name].pen_plan()
    assert len(tables) == len(sets)
    for s, t in zip(sets, tables, strict=True):
        head, *rows = cells(t)
        stem = files.stem(jobs[name].name, s)
        with open(built[name] / f"{stem}.settings.csv", newline="") as f:
            settings = list(csv.DictReader(f))
        assert len(rows) == len(settings) == len(s.pens)
        for row, want, pen in zip(rows, settings, s.pens, strict=True):
            got = dict(zip(head, row, strict=True))
            for column in ("operation", "power %", "speed mm/s", "machine speed", "passes", "machine Z"):
                assert got[column] == want[column]
            # the swatch's colour is named beside it, with its code
            assert got["colour"] == f"{colour_name(pen.color)} {pen.color.upper()}"


def test_colour_names_are_the_plain_ones():
    uls = ["#000000", "#FF0000", "#00FF00", "#FFFF00", "#0000FF", "#FF00FF", "#00FFFF", "#FF6600"]
    assert [colour_name(c) for c in uls] == ["black", "red", "green", "yellow", "blue", "magenta", "cyan", "orange"]
    assert [colour_name(c) for c in ("#A00000", "#0000A0", "#B4B4B4", "#FFFFFF", "#808080")] == [
        "dark red", "dark blue", "light grey", "white", "grey"]


def test_the_table_moves_are_steps_only_where_the_machine_has_no_per_pen_z(jobs, tmp_path):
    """The box's lid is healed: its defocused pass needs the table lowered by hand on the
    VLS3.50 (no per-pen Z) and not on the VLS4.60 (the pen carries the Z)."""
    job = jobs["box"]
    for machine, moves in (("uls-vls3.50", True), ("uls-vls4.60", False)):
        job.save(tmp_path / machine, machine=machine)
        steps = [t for _, t in page(tmp_path / machine).all("label")]
        lower = [t for t in steps if "Lower the table by 3 mm" in t]
        back = [t for t in steps if "Raise the table by 3 mm" in t]
        assert (len(lower), len(back)) == ((1, 1) if moves else (0, 0))
        if moves:
            assert steps.index(lower[0]) < steps.index(back[0])


@pytest.mark.parametrize("name", NAMES)
def test_the_pieces_to_take_out_are_drawn_once_each_where_they_are(jobs, built, name):
    """One hatched shape per removal step of the job, over the step's point: its top view, so
    of the step's area on one sheet (the area summed over its sheets, each at most once)."""
    job, p = jobs[name], page(built[name])
    removals = [r for s in job.stages for r in s.remove]
    drawn = p.all("path", class_="removal")
    assert len(removals) >= 1 and len(drawn) == len(removals)
    for (attrs, _), removal in zip(drawn, removals, strict=True):
        rings = [[tuple(map(float, xy.split())) for xy in re.split(r"[ML]", ring) if xy.strip()]
                 for ring in attrs["d"].split("Z") if ring.strip()]
        shape = Polygon(rings[0], rings[1:]) if len(rings) > 1 and Polygon(rings[0]).contains(Polygon(rings[1])) else None
        area = shape.area if shape is not None else sum(Polygon(r).area for r in rings)
        layers = len(removal["sheets"])
        assert removal["area"] / layers * 0.98 <= area <= removal["area"] * 1.02
        if layers == 1:
            assert area == pytest.approx(removal["area"], rel=0.02)
        assert any(Polygon(r).buffer(0.05).covers(Point(removal["point"])) for r in rings)
    steps = [t for _, t in p.all("label") if t.strip().startswith("Piece ")]
    assert len(steps) == len(removals)


@pytest.mark.parametrize("name", NAMES)
def test_one_checkbox_per_step_with_a_key_of_its_own(jobs, built, name):
    job, p = jobs[name], page(built[name])
    boxes = [a["data-step"] for a, _ in p.all("input", type="checkbox")]
    sets = job.pen_plan()
    labels = [t for _, t in p.all("label")]
    assert len(boxes) == len(set(boxes)) == len(labels)
    runs = [t for t in labels if t.strip().startswith("Run set ")]
    assert len(runs) == len(sets)
    # the steps are README.txt's, word for word (the run lines aside)
    readme = " ".join((built[name] / "README.txt").read_text().split())
    said = [" ".join(re.sub(r"^Piece \d+: ", "", t.strip()).split()) for t in labels if t not in runs]
    assert said and all(t in readme for t in said), [t for t in said if t not in readme]
    assert any(t.startswith("Lay ") for t in said) and any(t.startswith("Focus ") for t in said)


@pytest.mark.parametrize("name", NAMES)
def test_accessibility_basics(built, name):
    p = page(built[name])
    assert all(a.get("alt") for a, _ in p.all("img"))
    for attrs, _ in p.all("svg"):
        assert attrs.get("role") == "img"
    assert len(p.all("title")) >= 1 + len(p.all("svg"))  # the page's, and one per drawing
    stages = [a for a, _ in p.all("section", class_="stage")]
    heads = {a["id"] for a, _ in p.all("h2") if "id" in a}
    assert stages and all(a["aria-labelledby"] in heads for a in stages)
    swatches = len(re.findall(r'class="swatch"', (built[name] / "index.html").read_text()))
    named = [t for a, t in p.all("span", class_="colour")]
    assert swatches == len(named) and all(re.search(r"[a-z]+ #[0-9A-F]{6}$", t.strip()) for t in named)


def test_jupyter_shows_the_summary_with_the_picture(jobs):
    job = jobs["box"]
    html = job._repr_html_()
    p = Page(html)
    (img,) = p.all("img")
    assert img[0]["src"].startswith("data:image/svg+xml;base64,") and img[0]["alt"]
    rows = cells(html[html.index("<table"):])
    assert [r[0] for r in rows[1:]] == [str(k) for k in range(1, len(job.stages) + 1)]
    assert job._repr_svg_() is not None  # the picture alone stays, for front ends without HTML


# -- in a real browser -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    why = missing()
    if why is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run the browser tests: {why}")
        pytest.skip(why)
    with chromium() as b:
        yield b


@pytest.mark.parametrize("name", NAMES)
def test_in_chromium(jobs, built, browser, name, tmp_path):
    job, folder = jobs[name], built[name]
    url = (folder / "index.html").as_uri()
    context = browser.new_context(viewport={"width": 1000, "height": 1400})
    page_ = context.new_page()
    problems, requests = [], []
    page_.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page_.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page_.on("request", lambda r: requests.append(r.url))
    page_.goto(url)
    assert not problems, problems
    assert all(u.startswith(("file:", "data:")) for u in requests), requests  # no network

    # every linked file exists; every stage and set is on the page and shown
    links = page_.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
    local = [h for h in links if not h.startswith("#")]
    assert local and all((folder / h).is_file() for h in local)
    sets = job.pen_plan()
    for s in sets:
        assert page_.is_visible(f"#stage-{s.stage_number}-set-{s.number}")
    for k in range(1, len(job.stages) + 1):
        assert page_.is_visible(f"#stage-{k} h2")
    assert page_.locator("path.removal").count() == sum(len(s.remove) for s in job.stages)
    loaded = page_.evaluate("Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)")
    assert loaded

    # ticks persist across a reload, and the counter follows them
    boxes = page_.locator("input[data-step]")
    total = boxes.count()
    boxes.nth(0).check()
    boxes.nth(total - 1).check()
    page_.reload()
    assert not problems, problems
    ticked = page_.eval_on_selector_all("input[data-step]", "els => els.map(e => e.checked)")
    assert ticked == [True] + [False] * (total - 2) + [True]
    assert page_.text_content("#done") == "2" and page_.text_content("#total") == str(total)
    page_.click("#clear")
    page_.reload()
    assert page_.eval_on_selector_all("input[data-step]", "els => els.filter(e => e.checked).length") == 0

    # it reads on a phone: nothing wider than the screen but the tables' own scroll boxes
    page_.set_viewport_size({"width": 390, "height": 844})
    wide = page_.evaluate("document.documentElement.scrollWidth")
    assert wide <= 390
    shot = tmp_path / f"{name}.png"
    page_.set_viewport_size({"width": 1000, "height": 1400})
    page_.screenshot(path=str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # it prints one stage per page: each stage starts a page, the controls are left out
    page_.emulate_media(media="print")
    breaks = page_.eval_on_selector_all("section.stage", "els => els.map(e => getComputedStyle(e).breakBefore)")
    assert breaks == ["page"] * len(job.stages)
    assert page_.eval_on_selector("#clear", "e => getComputedStyle(e).display") == "none"
    pdf = page_.pdf()
    assert len(re.findall(rb"/Type\s*/Page\b", pdf)) >= len(job.stages) + 1
    context.close()


def test_screenshot_helper_writes_a_png(built, browser, tmp_path):
    """The helper scripts/make_sheet_images.py uses for docs/images."""
    path = tmp_path / "shot.png"
    screenshot(browser, (built["box"] / "index.html").as_uri(), str(path), 600, 400)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert io.BytesIO(path.read_bytes()).getbuffer().nbytes > 1000
