"""Property: every compiled job passes its own verify, or compile explains why it cannot.

Random stacks of rectangles and circles (up to 5 sheets), with random loose and weld
relations. A compiled job that fails its own ``verify()`` is a planner bug.
"""

from __future__ import annotations

import warnings

from build123d import Circle, Pos, Rectangle
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from stackcad import Stack
from stackcad.errors import PlanError, StackError

shape = st.one_of(
    st.tuples(st.just("rect"), st.integers(2, 14), st.integers(2, 10), st.integers(2, 8), st.integers(2, 8)),
    st.tuples(st.just("circle"), st.integers(3, 13), st.integers(3, 9), st.integers(2, 5)),
)
part = st.tuples(st.integers(0, 4), st.integers(0, 2), shape)  # (first sheet, extra sheets, shape)


def _sketch(s):
    if s[0] == "rect":
        _, x, y, w, h = s
        return Pos(5 * x, 5 * y) * Rectangle(5 * w, 5 * h)
    _, x, y, r = s
    return Pos(5 * x, 5 * y) * Circle(2.5 * r)


@st.composite
def stacks(draw):
    n = draw(st.integers(1, 5))
    specs = draw(st.lists(part, min_size=1, max_size=6))
    stack = Stack(sheets=n, thickness=3, size=(80, 60), name="random")
    placed = []  # (lo, hi, sketch)
    for i, (lo, extra, s) in enumerate(specs):
        lo = lo % n
        hi = min(n - 1, lo + extra)
        sk = _sketch(s)
        for plo, phi, other in placed:
            if plo <= hi and lo <= phi and sk.faces():
                sk = sk - other
        if not sk.faces() or sk.area < 4:  # nothing left of it
            continue
        # thin leftovers of the subtraction are not parts a maker would draw
        if min(min(f.bounding_box().size.X, f.bounding_box().size.Y) for f in sk.faces()) < 2:
            continue
        try:
            stack.extrude(sk, sheets=(lo, hi), name=f"p{i}")
        except StackError:
            continue
        placed.append((lo, hi, sk))
    touching = stack.touching() if stack.parts else []
    if touching:
        # loosen some touching pairs, weld some back; welding parts that do not touch
        # is refused at compile (tested in test_plan.py)
        for a, b in draw(st.lists(st.sampled_from(touching), max_size=4)):
            (stack.loosen if draw(st.booleans()) else stack.weld)(a, b)
    return stack


# derandomize: CI runs the same 15 examples every time (40 cost three minutes of the suite). To explore, set derandomize=False
# (the issue notes record a rare failure class found that way: bodies meeting in one sheet
# under a body laid on in a later stage)
@settings(
    max_examples=15,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(stacks())
def test_compiled_jobs_pass_their_own_verify(stack):
    if not stack.parts:
        return
    event(f"{len(stack.sheets)} sheets, {len(stack.bodies)} bodies")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            job = stack.compile()
        except PlanError as e:
            text = str(e)
            assert "sheet" in text, text  # an explained infeasibility names the sheet
            event("infeasible")
            return
    event(f"{len(job.stages)} stages")
    outcome = job.verify()
    assert outcome.ok, f"{stack.summary()}\n{outcome}"
