"""Figures of branches and curves: line styles per stability, legends, event labels, units, the multiplier panel."""

import pickle
from dataclasses import replace
from itertools import combinations

import matplotlib
import numpy as np
import pytest
from clocked import clocked_map, orbit_at

import orbits
from orbits.models.belt import coulomb_belt
from orbits.models.lure import Plant, relay_hysteresis_loop

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.text import Text  # noqa: E402

QUIET = dict(progress=False)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def relay():
    """The hysteresis-relay cycle in eps: stable up to a fold near eps = 4.126, unstable beyond it to a grazing."""
    plant = Plant.from_transfer_function([1.0], np.polymul([1, 1], [1, 0.2, 1]))
    s = relay_hysteresis_loop(plant, eps=1.0)
    return orbits.continuation(orbits.find_orbit(s, x0=[0, 0, 0], mode="plus"), "eps", (0.5, 6.0), **QUIET)


def fold_of(branch):
    return next(e for e in branch.events if e.kind == "fold")


def lines_styled(ax, style):
    return [ln for ln in ax.lines if ln.get_linestyle() == style and len(ln.get_xdata()) > 1]


def legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_stable_solid_unstable_dashed_switching_at_the_fold(relay):
    ax = relay.plot("period")
    fold = fold_of(relay)
    solid, dashed = lines_styled(ax, "-"), lines_styled(ax, "--")
    assert len(solid) == 1 and len(dashed) == 1
    # along the branch the stretch before the fold is stable and the one after it unstable (the frame's stability)
    frame = relay.frame
    at = {(round(e, 9), round(p, 9)): s for e, p, s in zip(frame["eps"], frame["period"], frame["stability"])}
    for line, want in ((solid[0], "stable"), (dashed[0], "unstable")):
        for x, y in zip(line.get_xdata(), line.get_ydata()):
            if (round(x, 9), round(y, 9)) in at:
                assert at[(round(x, 9), round(y, 9))] == want
    # the style changes exactly at the located fold: its tip is drawn, not cut off by the chord
    for end in (solid[0].get_xydata()[-1], dashed[0].get_xydata()[0]):
        np.testing.assert_allclose(end, [fold.value, fold.point.period], rtol=1e-12)
    assert max(solid[0].get_xdata()) == pytest.approx(fold.value, rel=1e-12)
    assert ax.get_xlabel() == "eps" and ax.get_ylabel() == "period"


def test_legend_explains_line_styles_and_each_event_kind(relay):
    ax = relay.plot("period")
    texts = legend_texts(ax)
    assert texts[:2] == ["stable", "unstable"]
    assert "LP: fold" in texts and "G: grazing" in texts
    handles = dict(zip(texts, ax.get_legend().legend_handles))
    for e in relay.events:
        assert handles[f"{e.label}: {e.kind}"].get_marker() == e.marker
    assert handles["stable"].get_linestyle() == "-" and handles["unstable"].get_linestyle() == "--"


def test_neutral_points_are_open_circles(relay):
    i = 5
    neutral = replace(relay.points[i], multipliers=np.array([1.0 + 0j, 0.2 + 0j]))
    assert neutral.stability == "neutral"
    branch = orbits.Branch(relay.system, "eps", relay.points[:i] + (neutral,) + relay.points[i + 1:], [], {})
    ax = branch.plot("period")
    circles = [ln for ln in ax.lines if ln.get_linestyle() == "None" and ln.get_marker() == "o"]
    assert len(circles) == 1 and circles[0].get_markerfacecolor() in ("white", (1.0, 1.0, 1.0, 1.0))
    np.testing.assert_allclose(circles[0].get_xydata(), [[neutral.value, neutral.period]])
    assert "neutral point (|μ| = 1)" in legend_texts(ax)
    # the stretches on either side of the neutral point are stable: one solid line runs through it
    (solid,) = lines_styled(ax, "-")
    assert any(np.allclose(v, [neutral.value, neutral.period], rtol=1e-14) for v in solid.get_xydata()[1:-1])


def test_coincident_events_share_one_label_and_no_labels_overlap(relay):
    fold = fold_of(relay)
    P = fold.point.period
    b = orbits.continuation(orbits.find_orbit(relay.system, x0=[0, 0, 0], mode="plus"), "eps", (0.5, 6.0),
                            events={"at_fold": lambda p: p.period - P, "above": lambda p: p.period - (P + 0.036),
                                    "below": lambda p: p.period - (P - 0.036)}, **QUIET)
    assert sorted(e.label for e in b.events) == sorted(["LP", "G", "at_fold", "above", "below"])
    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    b.plot("period", ax=ax)
    texts = [t.get_text() for t in ax.texts]
    joined = [t for t in texts if "LP" in t]
    assert len(joined) == 1 and "at_fold" in joined[0].split(", ")  # the fold and the event at it: one label
    assert sorted(w for t in texts for w in t.split(", ")) == sorted(["LP", "G", "at_fold", "above", "below"])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [Text.get_window_extent(t, renderer) for t in ax.texts]  # the text alone, not a leader line
    # the events are close enough that labels put beside each at the same offset would overlap
    anchors = ax.transData.transform([t.xy for t in ax.texts])
    height = max(b.height for b in boxes)
    assert any(abs(u[1] - v[1]) < height and abs(u[0] - v[0]) < 5 for u, v in combinations(anchors, 2))
    for a, c in combinations(boxes, 2):
        assert not a.overlaps(c), (a, c)
    frame = ax.get_window_extent(renderer)
    for box in boxes:  # and each label stays inside the axes
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def test_events_not_located_are_hollow_grey_and_marked(relay):
    lost = replace(fold_of(relay), located=False)
    branch = orbits.Branch(relay.system, "eps", relay.points, [lost], {})
    ax = branch.plot("period")
    marker = next(ln for ln in ax.lines if ln.get_marker() == lost.marker and ln.get_linestyle() == "None")
    assert marker.get_markerfacecolor() == "none" and marker.get_markeredgecolor() == "0.55"
    assert [t.get_text() for t in ax.texts] == ["LP?"]
    assert "LP: fold (not located)" in legend_texts(ax)


def test_axis_labels_carry_the_models_units():
    s = coulomb_belt()
    b = orbits.continuation(orbits.find_orbit(s, x0=[0, 0.5], mode="stick"), "c", (0.0, 0.6), **QUIET)
    ax = b.plot("period")
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("c [N s/m]", "period [s]")
    assert b.plot("amplitude_v").get_ylabel() == "amplitude_v [m/s]"
    assert b.plot("T1").get_ylabel() == "T1 [s]"
    assert b.plot("max_abs_multiplier").get_ylabel() == "max_abs_multiplier"
    assert orbits.Branch(None, "c", b.points, b.events, b.stops).plot("period").get_xlabel() == "c"  # no system


def test_units_are_declared_checked_and_kept():
    s = coulomb_belt()
    assert s.units == {"x": "m", "v": "m/s", "m": "kg", "k": "N/m", "c": "N s/m", "Fs": "N", "Fk": "N", "vb": "m/s"}
    assert s.time_unit == "s" and s.unit("vb") == "m/s"
    for other in (pickle.loads(pickle.dumps(s)), s.reversed()):
        assert other.units == s.units and other.time_unit == "s"
    plain = orbits.HybridSystem(("x", "v"), {"k": 1.0}, units={"x": "m"})
    assert plain.units == {"x": "m"} and plain.unit("v") == "" and plain.time_unit == ""
    with pytest.raises(orbits.ModelError, match=r"\['q', 'time'\].*time_unit"):
        orbits.HybridSystem(("x",), {"k": 1.0}, units={"q": "m", "time": "s"})
    with pytest.raises(orbits.ModelError, match="must be a string"):
        orbits.HybridSystem(("x",), {"k": 1.0}, units={"x": 3})
    with pytest.raises(orbits.ModelError, match="neither a state nor a parameter"):
        s.unit("nope")


def test_multiplier_panel_shows_each_modulus_and_the_unit_circle(relay):
    fig, (ax, mu_ax) = relay.plot("period", multipliers=True)
    assert ax.figure is fig is mu_ax.figure and ax.get_xlabel() == "" and mu_ax.get_xlabel() == "eps"
    circle = [ln for ln in mu_ax.lines if np.allclose(ln.get_ydata(), 1.0) and len(ln.get_ydata()) == 2]
    assert len(circle) == 1
    moduli = [ln for ln in mu_ax.lines if len(ln.get_xdata()) > 2]
    assert len(moduli) == relay.points[0].multipliers.size == 2
    assert mu_ax.get_yscale() == "log"  # |μ| spans 1e-7 … 1e21 (it blows up at the grazing)
    # every point of the branch is on the panel with its own |μ| (sorted, largest first)
    for p in relay.points[::6]:
        expected = np.sort(np.abs(p.multipliers))[::-1]
        for line, m in zip(moduli, expected):
            drawn = line.get_ydata()[np.isclose(line.get_xdata(), p.value, rtol=0, atol=1e-14)]
            assert np.any(np.isclose(drawn, m, rtol=1e-12)), (p.value, m, drawn)
    # the largest modulus crosses the circle at the fold
    fold = fold_of(relay)
    top = moduli[0]
    at_fold = top.get_ydata()[np.isclose(top.get_xdata(), fold.value, rtol=0, atol=1e-12)]
    assert at_fold.size and np.all(np.abs(at_fold - 1.0) < 1e-6)


def test_multiplier_panel_into_given_axes(relay):
    fig, (top, bottom) = plt.subplots(2, 1)
    out = relay.plot("period", ax=top, multipliers=bottom)
    assert out == (fig, (top, bottom)) and bottom.get_ylabel().startswith("|μ|")


def test_unknown_column_is_a_model_error_naming_the_columns(relay):
    with pytest.raises(orbits.ModelError, match=r"no column 'stable'.*'is_stable', 'stability'"):
        relay.plot("stable")


def test_branches_drawn_together_share_one_legend(relay):
    fig, ax = plt.subplots()
    relay.plot("period", ax=ax, label="first")
    relay.plot("period", ax=ax, label="second")
    texts = legend_texts(ax)
    assert texts.count("stable") == 1 and texts.count("LP: fold") == 1
    assert "first" in texts and "second" in texts


def test_curve_of_period_doublings_in_its_parameter_plane():
    """x ↦ λ − x² + μ x doubles its period on λ = (1 + μ)(3 − μ)/4; the curve is drawn on that parabola."""
    s = clocked_map(("x",), {"lam": 0.5, "mu": 0.0}, lambda x, p: [p.lam - x[0] ** 2 + p.mu * x[0]])
    b = orbits.continuation(orbit_at(s, [0.4], {"lam": 0.5, "mu": 0.0}), "lam", (0.0, 1.0), **QUIET)
    curve = orbits.continue_event(next(e for e in b.events if e.kind == "period_doubling"), "mu", (-0.5, 0.5), **QUIET)
    ax = curve.plot()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("mu", "lam")
    (line,) = [ln for ln in ax.lines if len(ln.get_xdata()) > 1]
    mu, lam = line.get_xdata(), line.get_ydata()
    np.testing.assert_allclose(lam, (1 + mu) * (3 - mu) / 4, atol=1e-10)
    # on a period-doubling curve the critical multiplier is on the circle by definition: style by the others
    assert legend_texts(ax) == ["stable (critical μ aside)"]
    with pytest.raises(orbits.ModelError, match="no column 'nope'"):
        curve.plot(x="nope")
