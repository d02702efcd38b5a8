"""The orbits command line."""

import json
import textwrap

import numpy as np
import pandas as pd
import pytest

import orbits
from orbits.cli import main


def test_find_prints_the_orbit(capsys):
    assert main(["find", "relay"]) == 0
    out = capsys.readouterr().out
    assert "period       3.67975067086" in out and "stable       yes" in out


def test_find_json_and_parameter_override(capsys):
    assert main(["find", "belt", "-p", "vb=0.2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["params"]["vb"] == 0.2 and data["stable"] is True
    assert sorted(m for m, _ in data["signature"]) == ["slip_slow", "stick"]


@pytest.mark.parametrize("argv, message", [
    (["find", "nope"], "no bundled model 'nope'"),
    (["find", "relay", "-p", "q=1"], "unknown parameter 'q'"),
    (["find", "relay", "-p", "d"], "must look like name=value"),
    (["find", "relay", "-p", "d=abc"], "is not a number"),
])
def test_errors_are_one_line_and_exit_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_a_users_model_file(tmp_path, capsys):
    model = tmp_path / "mine.py"
    model.write_text(textwrap.dedent("""
        from orbits.models.lure import Plant, relay_hysteresis_loop
        system = relay_hysteresis_loop(Plant.from_transfer_function([1.0], [1.0, 1.0, 1.0]), d=1.0, eps=0.2)
        x0, mode = [0.0, 0.0], "plus"
    """))
    assert main(["find", str(model), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["system"] == "relay_hysteresis"


def test_list(capsys):
    assert main(["find", "--list"]) == 0
    assert "relay" in capsys.readouterr().out


# ------------------------------------------------------------------ --solver, --plot, curve, switch
LOGISTIC = """
import orbits
system = orbits.HybridSystem(("x", "theta"), {"lam": 0.5, "mu": 0.0}, name="clocked")
x, theta = system.states
p = system.params
system.add_mode("hold", [0, 1])
system.add_event("tick", theta - 1, +1)
system.add_transition("hold", "tick", "hold", reset=[p.lam - x ** 2 + p.mu * x, 0])
x0, mode = [0.4, 0.0], "hold"
"""
"""x ↦ λ − x² + μ x as a clocked hybrid system (see tests/clocked.py): its fixed point doubles its period on
λ = (1 + μ)(3 − μ)/4, and for μ = 0 the 2-cycle born at λ = 3/4 is x = (1 ± √(4λ − 3))/2."""


@pytest.fixture
def logistic(tmp_path):
    path = tmp_path / "logistic.py"
    path.write_text(LOGISTIC)
    return str(path)


def test_solver_flag_reaches_the_solver(monkeypatch, capsys):
    import importlib

    cli, module = importlib.import_module("orbits.cli"), importlib.import_module("orbits.continuation")
    seen = []
    real_find, real_continuation = cli.find_orbit, module.continuation

    def find(*args, **kwargs):
        seen.append(("find", kwargs["solver"].method))
        return real_find(*args, **kwargs)

    def continuation(*args, **kwargs):
        seen.append(("continue", kwargs["solver"].method))
        return real_continuation(*args, **kwargs)

    monkeypatch.setattr(cli, "find_orbit", find)
    monkeypatch.setattr(module, "continuation", continuation)
    assert main(["find", "relay", "--solver", "newton"]) == 0
    assert "period       3.67975067086" in capsys.readouterr().out  # the same cycle as IPOPT finds
    assert main(["continue", "belt", "c", "0", "0.05", "--solver", "ipopt", "--max-points", "5"]) == 0
    assert seen == [("find", "newton"), ("find", "ipopt"), ("continue", "ipopt")]
    with pytest.raises(SystemExit) as exc:  # argparse names the choices
        main(["find", "relay", "--solver", "simplex"])
    assert exc.value.code == 2 and "invalid choice: 'simplex'" in capsys.readouterr().err


def test_continue_plot_is_the_branch_figure_with_the_multiplier_panel(monkeypatch, tmp_path, capsys):
    import importlib

    import matplotlib.image

    cli = importlib.import_module("orbits.cli")
    real_save, figures = cli._save_figure, []

    def save(make, path):
        real_save(lambda: figures.append(make()) or figures[-1], path)

    monkeypatch.setattr(cli, "_save_figure", save)
    png = tmp_path / "belt.png"
    assert main(["continue", "belt", "c", "0", "0.6", "--plot", str(png), "--multipliers", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stops"]["backward"] == {"reason": "bound", "message": "reached the bound c = 0", "value": 0.0,
                                         "status": None}
    assert data["stops"]["forward"]["reason"] == "event" and data["events"][0]["label"] == "G"
    (fig,) = figures
    top, panel = fig.axes
    assert (top.get_ylabel(), panel.get_xlabel()) == ("period [s]", "c [N s/m]")  # the belt's units
    assert [t.get_text() for t in top.texts] == ["G"] and panel.get_ylabel() == "|μ|"
    assert matplotlib.image.imread(png).shape[0] > 500


def test_curve_of_the_belt_grazing_follows_the_critical_speed(tmp_path, capsys):
    """The grazing of the damped belt, traced in (vb, c), lies on the critical speed of an independent root-find,
    and the end event's rate (the grazing's test function) vanishes at every point of the curve."""
    from test_continuation import belt_critical_speed

    out = tmp_path / "graze"
    argv = ["curve", "belt", "c", "0.05", "0.6", "--along", "vb", "0.05", "3", "-p", "c=0.2", "-p", "vb=0.2",
            "--x0", "0,0.2", "--event", "grazing", "--out", str(out), "--plot", str(tmp_path / "graze.png"), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "grazing" and data["parameters"] == ["vb", "c"] and data["from"]["kind"] == "grazing"
    assert {s["reason"] for s in data["stops"].values()} == {"bound"}
    saved = json.loads(out.with_suffix(".json").read_text())
    test = saved["test"]
    assert test.startswith("grazing:")
    for point in saved["points"]:
        assert abs(point["tests"][test]) < 1e-9
    frame = pd.read_csv(out.with_suffix(".csv"))
    assert frame["c"].min() == pytest.approx(0.05) and frame["c"].max() == pytest.approx(0.6)
    for c, vb in list(zip(frame["c"], frame["vb"]))[::5]:
        assert vb == pytest.approx(belt_critical_speed(c), abs=1e-9)
    assert (tmp_path / "graze.png").stat().st_size > 0


def test_curve_of_a_period_doubling_from_a_saved_branch(logistic, tmp_path, capsys):
    saved = tmp_path / "b"
    assert main(["continue", logistic, "lam", "0", "1", "--out", str(saved)]) == 0
    assert "0 period_doubling    lam = 0.75" in capsys.readouterr().out  # the index --event takes
    out = tmp_path / "pd"
    assert main(["curve", logistic, "mu", "-0.5", "0.5", "--branch", str(saved), "--event", "0", "--out", str(out)]) == 0
    assert "period_doubling curve in (lam, mu)" in capsys.readouterr().out
    frame = pd.read_csv(out.with_suffix(".csv"))
    mu, lam = frame["mu"].to_numpy(), frame["lam"].to_numpy()
    assert mu.min() == pytest.approx(-0.5) and mu.max() == pytest.approx(0.5)
    np.testing.assert_allclose(lam, (1 + mu) * (3 - mu) / 4, atol=1e-10)


def test_switch_onto_the_doubled_orbit(logistic, tmp_path, capsys):
    out, png = tmp_path / "two", tmp_path / "two.png"
    argv = ["switch", logistic, "0", "1", "--along", "lam", "0", "1", "--out", str(out), "--plot", str(png), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["from"]["kind"] == "period_doubling" and data["from"]["value"] == pytest.approx(0.75, abs=1e-10)
    assert data["stops"]["forward"] == {"reason": "bound", "message": "reached the bound lam = 1", "value": 1.0,
                                        "status": None}
    points = json.loads(out.with_suffix(".json").read_text())["points"]
    assert len(points) >= 3 and all(len(p["signature"]) == 2 for p in points)
    for p in points[1:]:  # past the switching point, the 2-cycle of the closed form
        lam, x = p["value"], np.sort(np.array(p["states"])[:, 0])
        root = np.sqrt(4 * lam - 3)
        np.testing.assert_allclose(x, [(1 - root) / 2, (1 + root) / 2], atol=1e-10)
    assert png.stat().st_size > 0


@pytest.mark.parametrize("argv, message", [
    (["curve", "{model}", "mu", "-0.5", "0.5", "--along", "lam", "0", "1", "--event", "7"],
     "--event 7: no event of that index. Its events: 0 period_doubling at lam = 0.75"),
    (["curve", "{model}", "mu", "-0.5", "0.5", "--along", "lam", "0", "1", "--event", "fold"],
     "--event fold: the branch has no such event"),
    (["curve", "{model}", "mu", "-0.5", "0.5", "--along", "lam", "zero", "1", "--event", "PD"],
     "--along lam: LOW and HIGH must be numbers"),
    (["curve", "{model}", "nope", "-0.5", "0.5", "--along", "lam", "0", "1", "--event", "PD"],
     "unknown parameter 'nope'"),
    (["switch", "{model}", "0", "1", "--branch", "{tmp}/missing"], "no saved branch"),
    (["switch", "{model}", "0", "1", "--branch", "{tmp}/missing", "-p", "mu=0.1"], "-p set the start of a fresh"),
    (["switch", "belt", "0", "0.6", "--along", "c", "0", "0.6", "--event", "0"], "branch switching needs a period "
     "doubling"),
])
def test_curve_and_switch_refuse_bad_input_with_status_2(logistic, tmp_path, capsys, argv, message):
    argv = [a.format(model=logistic, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_chart_workers_get_the_model_file_by_content(tmp_path, monkeypatch, capsys):
    """Issue 17, finding 3: workers received the model file's path, which a worker started elsewhere does not
    have. They now receive its text: with the file gone before the jobs start, two worker processes still build
    the model, and the chart is the logistic map's fixed-point period (one tick) everywhere."""
    import orbits.charts

    model = tmp_path / "logistic.py"
    model.write_text(LOGISTIC)
    real = orbits.charts.run_jobs

    def without_the_file(*args, **kwargs):
        model.unlink()
        return real(*args, **kwargs)

    monkeypatch.setattr("orbits.charts.run_jobs", without_the_file)
    assert main(["chart", str(model), "--x", "lam", "0.3", "0.6", "2", "--y", "mu", "0", "0.1", "2",
                 "--workers", "2", "--json"]) == 0
    assert not model.exists()
    values = json.loads(capsys.readouterr().out)["period"]
    # λ below (1 + μ)(3 − μ)/4 the fixed point is the cycle, one tick long (found once, not traversed twice)
    assert np.allclose(values, 1.0), values


def test_a_cycle_the_simulation_meets_after_two_turns_is_returned_once():
    """x ↦ λ − x² + μx at λ = 0.6, μ = 0.1: the fixed point's multiplier μ − 2x* ≈ −0.79 makes the approach
    alternate, so the simulation recurs first after two ticks; find_orbit gave the fixed point traversed twice
    (period 2). It is the fixed point x* = (μ − 1 + √((1 − μ)² + 4λ))/2, period one tick."""
    namespace = {}
    exec(LOGISTIC, namespace)
    orbit = orbits.find_orbit(namespace["system"], x0=[0.4, 0.0], mode="hold", params={"lam": 0.6, "mu": 0.1})
    x_star = (0.1 - 1 + np.sqrt(0.9 ** 2 + 4 * 0.6)) / 2
    assert orbit.period == pytest.approx(1.0, rel=1e-12) and len(orbit.signature) == 1
    assert orbit.states[0, 0] == pytest.approx(x_star, abs=1e-12)
    assert orbit.multipliers[0].real == pytest.approx(0.1 - 2 * x_star, abs=1e-10)


def test_the_version_is_printed(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"orbits {version('orbits')}"


def test_a_missing_optional_group_names_what_to_install():
    from orbits.extras import require

    with pytest.raises(orbits.ModelError, match=r"pip install 'orbits\[dask\]'"):
        require("no_such_module_of_orbits.distributed", "dask", "a Dask scheduler")
