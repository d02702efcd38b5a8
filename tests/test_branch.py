"""Branch data: frame, events, atomic save and load, plots, progress; bad input to continuation."""

import json

import numpy as np
import pytest

import orbits
from orbits.models.lure import Plant, relay_hysteresis_loop


@pytest.fixture(scope="module")
def branch():
    plant = Plant.from_transfer_function([1.0], np.polymul([1, 1], [1, 0.2, 1]))
    s = relay_hysteresis_loop(plant, eps=1.0)
    return orbits.continuation(orbits.find_orbit(s, x0=[0, 0, 0], mode="plus"), "eps", (0.5, 6.0), progress=False)


def test_frame_has_the_columns_users_need(branch):
    f = branch.frame
    for col in ("eps", "period", "is_stable", "max_abs_multiplier", "amplitude_x1", "T1", "T2", "signature"):
        assert col in f.columns
    assert len(f) == len(branch.points)
    assert f["is_stable"].any() and not f["is_stable"].all()  # the fold separates stable from unstable
    events = branch.event_frame()
    assert list(events["kind"]) == [e.kind for e in branch.events]


def test_save_and_load_round_trip(tmp_path, branch):
    js, csv = branch.save(tmp_path / "b")
    assert js.exists() and csv.exists()
    back = orbits.Branch.load(tmp_path / "b", branch.system)
    np.testing.assert_array_equal(back.frame["period"], branch.frame["period"])
    assert [e.kind for e in back.events] == [e.kind for e in branch.events]
    assert back.events[0].orbit.period == pytest.approx(branch.events[0].point.period)


def test_loading_a_corrupt_or_foreign_file_is_a_clear_error(tmp_path):
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(orbits.ModelError, match="corrupt JSON"):
        orbits.Branch.load(tmp_path / "x")
    (tmp_path / "y.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(orbits.ModelError, match="not a saved branch"):
        orbits.Branch.load(tmp_path / "y")
    with pytest.raises(orbits.ModelError, match="no saved branch"):
        orbits.Branch.load(tmp_path / "missing")


def test_plot_marks_and_labels_events(branch):
    import matplotlib

    matplotlib.use("Agg")
    ax = branch.plot("period")
    texts = [t.get_text() for t in ax.texts]
    assert "LP" in texts  # the fold
    styles = {line.get_linestyle() for line in ax.lines}
    assert "-" in styles and "--" in styles
    assert ax.get_xlabel() == "eps"


def test_progress_bar_runs(capsys, branch):
    orbit = branch.events[0].orbit
    b = orbits.continuation(orbit, "eps", (3.9, 4.2), progress=True, max_points=5)
    assert len(b.points) >= 2


def test_bad_continuation_input(branch):
    orbit = branch.events[0].orbit
    with pytest.raises(orbits.ModelError, match="unknown parameter 'nope'"):
        orbits.continuation(orbit, "nope", (0, 1))
    with pytest.raises(orbits.ModelError, match="outside the bounds"):
        orbits.continuation(orbit, "eps", (5.0, 6.0))
    with pytest.raises(orbits.ModelError, match="low < high"):
        orbits.continuation(orbit, "eps", (6.0, 5.0))
    with pytest.raises(orbits.ModelError, match="unknown event kinds"):
        orbits.continuation(orbit, "eps", (0.5, 6.0), detect=("folds",))
    with pytest.raises(orbits.ModelError, match="period_doubling"):
        orbits.switch_branch(branch.events[0], (0.5, 6.0))
