"""Issue 17's numbered findings, one test each where the behaviour is now fixed: the command line and the API
end in a named error with one line (exit 2 for bad input, 1 for no orbit, 130 for an interrupt), never a
traceback, a hang, or a silent answer. (Finding 3's model files by content is in test_cli.py, finding 6's wide
steps in test_continuation_api.py, finding 9 in test_report_render.py.)"""

import json
import stat

import numpy as np
import pytest

import orbits
from helpers import relay1
from orbits.cli import main


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def test_1_a_relay_without_hysteresis_that_comes_to_rest_is_no_orbit(capsys):
    """`orbits find relay -p d=0` raised a TypeError inside the violation message; now: no orbit, and why."""
    assert main(["find", "relay", "-p", "d=0"]) == 1
    assert "no orbit found" in one_line(capsys)


@pytest.mark.parametrize("name", ["_x", "slip_", "a__b", "glissé"])
def test_2_names_casadi_rejects_as_function_names_work(name):
    """Legal Python identifiers that CasADi refuses as Function names are accepted and flow at find time."""
    s = orbits.HybridSystem(("x",), {"d": 1.0})
    x = s.states[0]
    s.add_mode(name, [-x + 1])
    s.add_mode("back", [-x - 1])
    s.add_event("up", x - 0.5, +1)
    s.add_event("down", x + 0.5, -1)
    s.add_transition(name, "up", "back")
    s.add_transition("back", "down", name)
    orbit = orbits.find_orbit(s, x0=[0.0], mode=name)
    assert orbit.period > 0 and orbit.residual <= 1e-12


def test_3_a_malformed_scheduler_address_is_bad_input(capsys):
    argv = ["chart", "belt", "--x", "k", "0.5", "1", "2", "--y", "c", "0", "0.1", "2", "--scheduler", "nonsense"]
    assert main(argv) == 2
    assert "scheduler must be an address" in one_line(capsys)


def test_4_saved_names_are_kept_whole_and_follow_the_umask(tmp_path, capsys):
    """--out runs/belt_c0.0 and runs/belt_c0.1 once both wrote belt_c0.*, the second over the first; files were 0600."""
    for c in ("0.0", "0.1"):
        assert main(["continue", "belt", "vb", "0.4", "0.6", "--out", str(tmp_path / f"belt_c{c}")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["belt_c0.0.csv", "belt_c0.0.json", "belt_c0.1.csv",
                                                          "belt_c0.1.json"]
    mode = stat.S_IMODE((tmp_path / "belt_c0.1.json").stat().st_mode)
    assert mode & 0o044, oct(mode)  # readable by group and others under the usual umask 022
    capsys.readouterr()
    assert main(["continue", "belt", "vb", "0.4", "0.6", "--out", "/proc/no/such/dir/x"]) == 2
    assert "cannot write" in one_line(capsys)


def test_5_an_interrupt_is_one_line_and_exit_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("orbits.cli.find_orbit", interrupted)
    assert main(["find", "relay"]) == 130
    assert one_line(capsys)


@pytest.mark.parametrize("options, message", [
    (dict(max_points=0), "max_points must be an integer ≥ 2"),
    (dict(max_points=2.5), "max_points must be an integer ≥ 2"),
    (dict(max_points="3"), "max_points must be an integer ≥ 2"),
    (dict(samples=0), "samples must be an integer ≥ 1"),
    (dict(tol=0.0), "tol"),
    (dict(period_limit=0), "period_limit"),
    (dict(max_corrector=0), "max_corrector must be an integer ≥ 1"),
])
def test_6_continuation_settings_are_validated(options, message):
    with pytest.raises(orbits.ModelError, match=message):
        orbits.Continuation(**options)


def test_6_an_unknown_option_is_named():
    with pytest.raises(orbits.ModelError, match="nonsense"):
        orbits.Continuation().replace(nonsense=1)


def test_6_detect_takes_one_kind_as_a_kind():
    assert orbits.Continuation(detect="fold").detect == ("fold",)


@pytest.mark.parametrize("bad, message", [
    (dict(ipopt_options={"nonsense": 1}), "not accepted by IPOPT"),
    (dict(tol=0.0), "tol"),
])
def test_6_solver_settings_are_validated(bad, message):
    with pytest.raises(orbits.ModelError, match=message):
        orbits.Shooting(**bad)


def test_6_params_as_a_list_and_bad_t_max_are_named():
    with pytest.raises(orbits.ModelError, match="params must be a mapping"):
        orbits.HybridSystem(("x",), ["k"])
    from orbits.models.belt import coulomb_belt

    belt = coulomb_belt()
    for t_max in (0.0, -1.0, float("nan")):
        with pytest.raises(orbits.ModelError, match="t_max"):
            orbits.find_orbit(belt, x0=[0.0, 0.5], mode="stick", t_max=t_max)


@pytest.mark.parametrize("content, message", [
    (None, "is a folder"),
    ("{}", "format"),
    ('{"format": "orbits.branch/1"}', "not a complete saved branch"),
    ("[" * 100000 + "]" * 100000, "not a saved branch"),
])
def test_7_malformed_files_are_model_errors(tmp_path, content, message):
    target = tmp_path / "b.json"
    if content is None:
        target.mkdir()
    else:
        target.write_text(content)
    with pytest.raises(orbits.ModelError, match=message):
        orbits.Branch.load(tmp_path / "b")


def test_7_a_branch_of_another_system_is_refused(tmp_path):
    from orbits.models.belt import coulomb_belt
    from orbits.models.lure import Plant, relay_loop

    belt = coulomb_belt(vb=0.5)
    branch = orbits.continuation(orbits.find_orbit(belt, x0=[0.0, 0.5], mode="stick"), "vb", (0.4, 0.6),
                                 progress=False)
    branch.save(tmp_path / "b")
    other = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
    with pytest.raises(orbits.ModelError):
        orbits.Branch.load(tmp_path / "b", other)
    data = json.loads((tmp_path / "b.json").read_text())
    data["points"][0]["states"][0][0] = float("nan")
    (tmp_path / "b.json").write_text(json.dumps(data))
    with pytest.raises(orbits.ModelError, match="non-finite"):
        orbits.Branch.load(tmp_path / "b", belt)


@pytest.mark.parametrize("argv, message", [
    (["chart", "belt", "--x", "k", "0.5", "1", "-3", "--y", "c", "0", "0.1", "2"], "whole number of grid points"),
    (["chart", "belt", "--x", "k", "0.5", "1", "2.5", "--y", "c", "0", "0.1", "2"], "whole number of grid points"),
    (["chart", "belt", "--x", "k", "nan", "1", "2", "--y", "c", "0", "0.1", "2"], "must be finite"),
    (["chart", "belt", "--x", "k", "0.5", "1", "2", "--y", "k", "0", "0.1", "2"], "both vary"),
    (["chart", "belt", "--x", "k", "0.5", "1", "2", "--y", "c", "0", "0.1", "2", "--workers", "-1"], "--workers"),
    (["chart", "belt", "--x", "k", "0.5", "1", "2", "--y", "c", "0", "0.1", "2", "--workers", "0"], "--workers"),
    (["find", "relay", "-p", "d=1", "-p", "d=2"], "given twice"),
    (["find", "relay", "--x0", ""], "--x0 must be"),
])
def test_8_command_line_mistakes_are_bad_input(argv, message, capsys):
    assert main(argv) == 2
    assert message in one_line(capsys)


@pytest.mark.parametrize("body, message", [
    ("raise RuntimeError('boom')", "raised RuntimeError"),
    ("def f(:\n  pass", "syntax error"),
    ("system = 42\nx0, mode = [0], 'a'", "must be an orbits.HybridSystem"),
    ("import sys\nsys.exit(0)", "sys.exit"),
])
def test_8_a_broken_model_file_is_one_line(tmp_path, body, message, capsys):
    model = tmp_path / "m.py"
    model.write_text(body)
    assert main(["find", str(model)]) == 2
    assert message in one_line(capsys)


def test_5_an_interrupted_continuation_keeps_its_points():
    """Ctrl-C during a continuation (raised here from a user event at its 10th call): the interrupt goes on as
    a KeyboardInterrupt, carrying the branch so far, whose interrupted end says so; its points are the belt's."""
    from orbits.models.belt import coulomb_belt

    belt = coulomb_belt(vb=0.5)
    start = orbits.find_orbit(belt, x0=[0.0, 0.5], mode="stick")
    calls = []

    def ctrl_c(point):
        calls.append(point.value)
        if len(calls) == 10:
            raise KeyboardInterrupt
        return 1.0

    with pytest.raises(KeyboardInterrupt) as caught:
        orbits.continuation(start, "vb", (0.1, 1.0), events={"watch": ctrl_c}, progress=False)
    assert isinstance(caught.value, orbits.Interrupted)
    partial = caught.value.partial
    assert partial.stops["forward"].reason == "interrupted" and "not begun" in partial.stops["backward"].message
    assert 2 <= len(partial.points) <= 10
    for p in partial.points:  # undamped: t_stick + t_slip in closed form (models/belt.py)
        w, D = 1.0, 0.5
        assert p.period == pytest.approx(2 * D / p.value + (np.pi + 2 * np.arctan(p.value / (w * D))) / w, rel=1e-12)


def test_5_the_command_line_saves_the_partial_branch_and_exits_130(tmp_path, monkeypatch, capsys):
    import orbits.driver

    real, calls = orbits.driver.ContIterable.advance, []

    def advance(self, deadline):
        calls.append(1)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return real(self, deadline)

    monkeypatch.setattr("orbits.driver.ContIterable.advance", advance)
    out = tmp_path / "belt"
    assert main(["continue", "belt", "vb", "0.1", "1", "--out", str(out)]) == 130
    err = one_line(capsys)
    assert "interrupted after" in err and str(out) in err
    saved = orbits.Branch.load(out)
    assert saved.stops["forward"].reason == "interrupted" and len(saved.points) >= 2


# ---------------------------------------------------------------------- found by the probe run (tests/probes.py)
SIG = [("up", "hi"), ("down", "lo")]


def two_states():
    return orbits.HybridSystem(("x", "v"), {"k": 1.0})


PROBED = {
    "a string in a mode": (lambda: two_states().add_mode("m", [two_states().states[1], "x"]), "got SX, str"),
    "a string region": (lambda: two_states().add_mode("m", [0, 0], region="x > 0"), "got str"),
    "NaN in a mode": (lambda: two_states().add_mode("m", [0, float("nan")]), "non-finite number"),
    "a state and a parameter of one name": (lambda: orbits.HybridSystem(("x",), {"x": 1.0}), "both a state and a parameter"),
    "t_end a string": (lambda: orbits.simulate(relay1(), [0.0], "up", "ten"), "t_end must be"),
    "t_end None": (lambda: orbits.simulate(relay1(), [0.0], "up", None), "t_end must be"),
    "a signature that is a number": (lambda: orbits.find_orbit(relay1(), signature=42, x0=[0.0]), "sequence of"),
    "durations as strings": (lambda: orbits.find_orbit(relay1(), signature=SIG, states=[[-0.5], [0.5]],
                                                       durations=["a", "b"]), "durations must be numbers"),
    "states a string": (lambda: orbits.find_orbit(relay1(), signature=SIG, states="abc", durations=[1.0, 1.0]),
                        "states must be numbers"),
    "settings a string": (lambda: orbits.continuation(orbits.find_orbit(relay1(), x0=[0.0], mode="up"), "a", (0.5, 2),
                                                      settings="fast"), "must be an orbits.Continuation"),
    "unknown Shooting keyword": (lambda: orbits.Shooting(foo=1), "unknown option ['foo'] for Shooting"),
    "unknown Continuation keyword": (lambda: orbits.Continuation(foo=1), "unknown option ['foo'] for Continuation"),
    "continue_event of a number": (lambda: orbits.continue_event(42, "a", (0, 1)), "event of a branch"),
    "switch_branch of a string": (lambda: orbits.switch_branch("pd", (0, 1)), "event of a branch"),
    "a Box seed of −1": (lambda: orbits.Box([0.0], [1.0], 4, seed=-1), "Box seed"),
    "a Box seed that is a string": (lambda: orbits.Box([0.0], [1.0], 4, seed="abc"), "Box seed"),
    "census workers a string": (lambda: orbits.census(relay1(), [([0.0], "up")], workers="two"), "workers must be"),
    "census seeds that are not guesses": (lambda: orbits.census(relay1(), [([0.0], "up")], seeds=[42]), "seeds must be"),
    "a chart axis of strings": (lambda: orbits.chart(max, ("a", ["x"]), ("b", [1.0]), workers=1), "x axis"),
    "a chart axis with NaN": (lambda: orbits.chart(max, ("a", [1.0, np.nan]), ("b", [1.0]), workers=1), "finite"),
    "a chart of one parameter twice": (lambda: orbits.chart(max, ("a", [1.0]), ("a", [2.0]), workers=1), "both vary"),
    "a chart task that is not callable": (lambda: orbits.chart(42, ("a", [1.0]), ("b", [2.0]), workers=1), "callable"),
    "Branch.load(None)": (lambda: orbits.Branch.load(None), "file name must be"),
}


@pytest.mark.parametrize("case", list(PROBED))
def test_probed_bad_input_is_a_model_error(case):
    call, message = PROBED[case]
    with pytest.raises(orbits.ModelError) as caught:
        call()
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_a_census_file_with_nan_states_is_refused(tmp_path):
    system = relay1()
    orbits.census(system, [([0.0], "up")]).save(tmp_path / "c")
    data = json.loads((tmp_path / "c.json").read_text())
    data["cycles"][0]["states"][0][0] = float("nan")
    (tmp_path / "c.json").write_text(json.dumps(data))
    with pytest.raises(orbits.ModelError, match="non-finite"):
        orbits.Census.load(tmp_path / "c", system)


@pytest.mark.parametrize("argv, message", [
    (["continue", "belt", "vb", "0"], "the following arguments are required: high"),
    (["find", "relay", "--t-max", "abc"], "invalid float value"),
    (["chart", "belt", "--x", "vb", "0.3", "0.5", "2", "--y", "Fs", "1.5", "2", "2", "--x0", "1,2,3"], "--x0 has 3"),
    (["continue", "belt", "vb", "0.45", "0.55", "--plot", "fig.nope"], "give a figure file ending in one of"),
    (["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "2", "--seed", "-1"], "Box seed"),
    (["reproduce", "--only", "shen_wang", "--out", "/proc/x/y"], "cannot write"),
    ([], "give a command"),
])
def test_probed_command_lines_are_one_line_and_exit_2(argv, message, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors exit from inside parse_args
        code = exc.code
    assert code == 2
    assert message in one_line(capsys)


def test_a_start_on_a_centre_is_named_a_centre_not_a_traceback():
    """ẋ = v, v̇ = −x: every start is periodic. The early Newton try of find_orbit collapsed onto the rest point
    there and raised a bare ValueError (probe find-42); the motion is now reported as a centre."""
    s = orbits.HybridSystem(("x", "v"), {"k": 1.0}, name="centre")
    x, v = s.states
    s.add_mode("m", [v, -s.params.k * x])
    s.add_event("cross", x, +1)
    s.add_transition("m", "cross", "m")
    with pytest.raises(orbits.NoCycleFound) as caught:
        orbits.find_orbit(s, x0=[0.0, 1.0], mode="m")
    assert caught.value.status == "centre" and "\n" not in str(caught.value)
