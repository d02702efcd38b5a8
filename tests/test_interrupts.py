"""Ctrl-C: real SIGINTs (from a timer thread, or to a command's process group as a terminal sends them) stop
find, continuation, chart and census with what was computed; that partial result resumes to the whole.

References: the undamped belt's period in closed form, T = 2D/v_b + (π + 2 arctan(v_b/(ωD)))/ω
(models/belt.py); a chart task's own closed form; an uninterrupted census of the same starts.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import orbits
from orbits.models.belt import coulomb_belt

ROOT = Path(__file__).resolve().parents[1]
ORBITS = [sys.executable, "-m", "orbits.cli"]


def belt_period(vb: float, w: float = 1.0, D: float = 0.5) -> float:
    return 2 * D / vb + (np.pi + 2 * np.arctan(vb / (w * D))) / w


def sigint_after(seconds: float) -> threading.Timer:
    """A Ctrl-C to this process after ``seconds`` (Python runs the handler in the main thread)."""
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def interrupted_by(seconds: float, call):
    """``call()``'s Interrupted, raised by a SIGINT after ``seconds``."""
    timer = sigint_after(seconds)
    try:
        with pytest.raises(orbits.Interrupted) as caught:
            call()
    finally:
        timer.cancel()
    return caught.value


def test_an_interrupted_continuation_resumes_to_the_whole_branch(tmp_path):
    belt = coulomb_belt(vb=0.5)
    start = orbits.find_orbit(belt, x0=[0.0, 0.5], mode="stick")
    calls = []

    def ctrl_c(point):  # Ctrl-C at the 6th evaluation: deterministic, during the forward run
        calls.append(1)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return 1.0

    with pytest.raises(KeyboardInterrupt) as caught:
        orbits.continuation(start, "vb", (0.1, 1.0), events={"watch": ctrl_c}, progress=False, ds_max=0.05)
    partial = caught.value.partial
    assert isinstance(caught.value, orbits.Interrupted)
    assert partial.stops["forward"].reason == "interrupted"
    assert partial.stops["backward"].reason == "interrupted" and "not begun" in partial.stops["backward"].message
    assert partial.points[0].value == pytest.approx(0.5) and partial.points[-1].value < 1.0
    partial.save(tmp_path / "partial")
    loaded = orbits.Branch.load(tmp_path / "partial", belt)
    whole = orbits.resume_branch(loaded, (0.1, 1.0), progress=False, ds_max=0.05)
    assert {side: stop.reason for side, stop in whole.stops.items()} == {"forward": "bound", "backward": "bound"}
    values = np.array([p.value for p in whole.points])
    assert values[0] == pytest.approx(0.1, abs=1e-12) and values[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(values) > 0)  # one branch in arclength order, no point twice
    for p in whole.points:
        assert p.period == pytest.approx(belt_period(p.value), rel=1e-11)


def test_resume_refuses_a_branch_that_was_not_interrupted():
    belt = coulomb_belt(vb=0.5)
    branch = orbits.continuation(orbits.find_orbit(belt, x0=[0.0, 0.5], mode="stick"), "vb", (0.45, 0.55),
                                 progress=False)
    with pytest.raises(orbits.ModelError, match="no interrupted end"):
        orbits.resume_branch(branch, (0.45, 0.55))


def product_task(x, y):
    return x * y + 1.0


def slow_product(x, y):
    time.sleep(0.05)
    return x * y + 1.0


def test_a_real_sigint_stops_a_chart_with_its_rows_and_the_chart_resumes():
    xs, ys = np.linspace(0, 1, 4), np.linspace(0, 2, 30)
    exc = interrupted_by(0.5, lambda: orbits.chart(slow_product, ("a", xs), ("b", ys), workers=1, progress=False))
    part = exc.partial
    assert part.is_partial and 0 < len(part.rows_done) < ys.size
    done = list(part.rows_done)
    X, Y = np.meshgrid(xs, ys)
    np.testing.assert_array_equal(part.values[done], (X * Y + 1.0)[done])
    assert np.all(np.isnan(np.delete(part.values, done, axis=0)))
    rest = []

    def counted(x, y):
        rest.append(y)
        return product_task(x, y)

    whole = orbits.chart(counted, ("a", xs), ("b", ys), workers=1, progress=False, resume=part)
    assert not whole.is_partial and len(rest) == xs.size * (ys.size - len(done))
    np.testing.assert_array_equal(whole.values, X * Y + 1.0)


def test_a_chart_on_processes_stops_at_once_and_keeps_finished_rows():
    xs, ys = np.linspace(0, 1, 2), np.linspace(0, 2, 40)
    started = time.perf_counter()
    exc = interrupted_by(1.0, lambda: orbits.chart(slow_product, ("a", xs), ("b", ys), workers=2, progress=False))
    took = time.perf_counter() - started
    assert took < 1.0 + 2.0 * 40 * 2 * 0.05 / 2  # terminated, not left to finish the 40 rows (a hang check)
    part = exc.partial
    assert 0 < len(part.rows_done) < ys.size
    X, Y = np.meshgrid(xs, ys)
    np.testing.assert_array_equal(part.values[list(part.rows_done)], (X * Y + 1.0)[list(part.rows_done)])


def test_resume_refuses_a_chart_of_another_grid():
    part = orbits.Chart("a", "b", np.arange(3.0), np.arange(2.0), np.ones((2, 3)), "v", rows_done=(0,))
    with pytest.raises(orbits.ModelError, match="resume with the same axes"):
        orbits.chart(product_task, ("a", np.arange(4.0)), ("b", np.arange(2.0)), workers=1, resume=part)


def relay_system():
    from orbits.models import load

    return load("relay").build()


def relay_census(**options):
    return orbits.census(relay_system(), orbits.Box([-1, -1, -1], [1, 1, 1], 48, seed=3), workers=1, progress=False,
                         **options)


def test_an_interrupted_census_resumes_to_the_census_of_all_its_starts(tmp_path):
    t0 = time.perf_counter()
    whole = relay_census()
    exc = interrupted_by(0.5 * (time.perf_counter() - t0), relay_census)  # halfway, as the uninterrupted run went
    part = exc.partial
    assert part.is_partial and 0 < len(part.outcomes) < 48
    assert "Partial census" in part.summary()
    part.save(tmp_path / "part")
    system = relay_system()
    loaded = orbits.Census.load(tmp_path / "part", system)
    assert loaded.is_partial
    resumed = orbits.census(system, orbits.Box([-1, -1, -1], [1, 1, 1], 48, seed=3), workers=1, progress=False,
                            resume=loaded)
    assert not resumed.is_partial
    assert [o.label for o in resumed.outcomes] == [o.label for o in whole.outcomes]
    assert sorted(c.period for c in resumed.cycles) == pytest.approx(sorted(c.period for c in whole.cycles), rel=1e-12)
    with pytest.raises(orbits.ModelError, match="other t_max"):
        orbits.census(system, orbits.Box([-1, -1, -1], [1, 1, 1], 48, seed=3), workers=1, progress=False,
                      resume=loaded, t_max=77.0)


def vdp():
    s = orbits.HybridSystem(("x1", "x2"), {"mu": 1.0}, name="vdp")
    x1, x2 = s.states
    s.add_mode("vdp", [x2, s.params.mu * (1 - x1**2) * x2 - x1])
    s.add_event("up", x1, +1)
    s.add_transition("vdp", "up", "vdp")
    return s


def test_ctrl_c_inside_cvodes_is_an_interrupt_not_a_fault_of_the_model(capfd):
    """CVODES integrates this non-affine mode; a SIGINT during the continuation used to surface as a
    SimulationError ('CV_RHSFUNC_FAIL', the model blamed) with CasADi's dump of inputs on stdout."""
    start = orbits.find_orbit(vdp(), x0=[0.0, 2.0], mode="vdp")
    exc = interrupted_by(0.8, lambda: orbits.continuation(start, "mu", (0.2, 4.0), progress=False, ds_max=0.02))
    assert exc.partial.stops["forward"].reason == "interrupted"
    out = capfd.readouterr()
    assert "Input 0" not in out.out + out.err and "psolve" not in out.out + out.err


def run_interrupted(argv: list[str], after: float, cwd: Path) -> tuple[int, str, float]:
    """Run ``orbits argv`` as its own process group, send the group SIGINT after ``after`` seconds (as a
    terminal's Ctrl-C does: the workers get it too); (exit code, stderr, seconds from the signal to exit)."""
    proc = subprocess.Popen(ORBITS + argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    time.sleep(after)
    os.killpg(proc.pid, signal.SIGINT)
    sent = time.perf_counter()
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError(f"orbits {' '.join(argv)} hung after Ctrl-C") from None
    return proc.returncode, err.strip(), time.perf_counter() - sent


@pytest.mark.slow
@pytest.mark.parametrize("argv", [
    ["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "4000", "--workers", "2"],
    ["chart", "belt", "--x", "vb", "0.2", "1", "60", "--y", "c", "0", "0.3", "60", "--workers", "2"],
])
def test_ctrl_c_at_the_terminal_saves_the_partial_result(tmp_path, argv):
    out = tmp_path / "run"
    code, err, _ = run_interrupted(argv + ["--out", str(out)], 6.0, tmp_path)
    assert code == 130, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err and f"--resume {out}.json" in err, err
    saved = json.loads(Path(f"{out}.json").read_text())
    if argv[0] == "census":
        assert 0 < saved["searched"]["surveyed"] < 4000
    else:
        assert 0 < len(saved["rows_done"]) < 60


SLOW_VDP = """
import orbits
system = orbits.HybridSystem(("x1", "x2"), {"mu": 0.001}, name="vdp")
x1, x2 = system.states
system.add_mode("vdp", [x2, system.params.mu * (1 - x1**2) * x2 - x1])
system.add_event("up", x1, +1)
system.add_transition("vdp", "up", "vdp")
x0, mode = [0.0, 0.1], "vdp"
"""


@pytest.mark.slow
def test_ctrl_c_of_find_is_one_line_and_exit_130(tmp_path):
    """A weakly damped van der Pol oscillator settles slowly (about 20 s from this start)."""
    (tmp_path / "slow.py").write_text(SLOW_VDP)
    code, err, _ = run_interrupted(["find", "slow.py", "--t-max", "1e7"], 4.0, tmp_path)
    assert code == 130 and err.count("\n") == 0 and "interrupted" in err, err


def test_the_command_line_resumes_a_partial_chart(tmp_path):
    """The rows of the partial chart are kept as they are (-1 here, which no period is) and the others computed:
    the undamped belt's period in closed form, with D = (Fs − Fk)/k."""
    vbs, fss = np.linspace(0.2, 0.5, 4), np.linspace(1.4, 2.0, 4)
    values = np.full((4, 4), np.nan)
    values[[0, 2]] = -1.0
    orbits.Chart("vb", "Fs", vbs, fss, values, "period", rows_done=(0, 2)).save(tmp_path / "part")
    argv = ["chart", "belt", "--x", "vb", "0.2", "0.5", "4", "--y", "Fs", "1.4", "2", "4", "--workers", "1",
            "--resume", str(tmp_path / "part.json"), "--out", str(tmp_path / "whole")]
    done = subprocess.run(ORBITS + argv, cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    whole = orbits.Chart.load(tmp_path / "whole")
    assert not whole.is_partial
    np.testing.assert_array_equal(whole.values[[0, 2]], -1.0)
    for j in (1, 3):
        expected = [belt_period(vb, D=fss[j] - 1.0) for vb in vbs]
        np.testing.assert_allclose(whole.values[j], expected, rtol=1e-10)


@pytest.mark.slow
def test_ctrl_c_of_reproduce_writes_the_report_of_what_ran(tmp_path):
    out = tmp_path / "out"
    code, err, _ = run_interrupted(["reproduce", "--quick", "--only", "shen_wang", "--out", str(out)], 4.0, tmp_path)
    assert code == 130 and "Traceback" not in err, err  # a line per study run, then the interrupt's
    assert err.splitlines()[-1].startswith("orbits: interrupted during the study shen_wang") and "--resume" in err
    assert "INTERRUPTED (Ctrl-C)" in (out / "report.html").read_text()
    assert json.loads((out / "timings.json").read_text())["shen_wang"]["returncode"] == 130


def test_reproduce_resume_runs_only_the_studies_not_completed(tmp_path):
    """A study recorded complete in the same form is not run again; one recorded interrupted would be."""
    from orbits.report import TIMINGS, reproduce

    out = tmp_path / "out"
    out.mkdir()
    record = {"name": "ruderman", "returncode": 0, "seconds": 1.0, "quick": True, "log": str(out / "r.log")}
    (out / TIMINGS).write_text(json.dumps({"ruderman": record}))
    started = time.perf_counter()
    path = reproduce(out, quick=True, only=["ruderman"], progress=False, resume=True)
    assert time.perf_counter() - started < 20  # the study (minutes) did not run; only the report was written
    assert path.exists() and json.loads((out / TIMINGS).read_text())["ruderman"] == record
