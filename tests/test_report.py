"""``orbits reproduce --quick``: every study runs in its short form, no claim's verdict turns, and the report
opens in a real browser.

The studies run once per test session (the ``reproduced`` fixture, about 3 minutes: the slow tier,
``pytest -m slow``). The browser is Debian's chromium driven by Playwright; .ci/run installs
it and sets ORBITS_REQUIRE_BROWSER=1, so in CI a missing browser fails instead of skipping.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from orbits.studies import STUDIES

TABLES = {
    "shen_wang": ("cycles.csv", "fig7.csv", "critical_Ti2.5_K2.csv", "existence_vs_reach.csv", "census_points.csv",
                  "census_issue_point.json", "return_map_check.csv"),
    "ruderman": ("appendix_b.csv", "return_map.csv", "nonexistence.csv", "census.csv", "stick_slip_sequences.csv",
                 "chart_bc.csv", "fourth_return_map.csv", "fourth_find_orbit.csv", "fourth_census.csv"),
    "kollar_stepan": ("linear_boundary.csv", "equilibria.csv", "cycles.csv", "asymmetric.csv", "fig2_curves.csv",
                      "bistability.csv", "scale_free.csv", "smoothed_cycles.csv", "smoothed_branch.csv",
                      "smoothed_corner.csv"),
    "kollar_stepan_sampled": ("delayed_chart.csv", "delayed_boundary.csv", "critical_delay.csv", "lyapunov.csv"),
    "forced": ("buck_events.csv", "buck_branches.csv", "buck_feigenbaum.csv", "buck_diagram.csv",
               "buck_diagram_check.csv", "ball_branch.csv", "ball_events.csv", "ball_determinants.csv",
               "ball_feigenbaum.csv", "ball_chattering.csv"),
    "describing_functions": ("loops.csv", "astrom.csv", "hysteresis_sweep.csv"),
}

NEGATIVE = ("not confirmed", "not consistent", "not exact", "contradicted", "failed", "disagree", "differs",
            "not borne out", "does not hold", "not for every set", "not reproduced", "no convergence", "slightly off",
            "not computed", "not found", "see section", "see the tables", ".csv")
"""Words of the verdicts the studies give when a computation fails, disagrees with the paper or points at a table
instead of deciding ("see section 3", "NOT confirmed: see the tables", "the two flows disagree: see
series_orbits.csv", ...); matched case-insensitively anywhere in the verdict."""

FINDINGS = (
    ("ruderman", "Set 1 (three real roots)", "contradicted for con. 3 and con. 4"),
    ("ruderman", "Section 3.2: the complex pair of set 2", "slightly off (a rounding of the roots)"),
    ("kollar_stepan", "With one of the approximate spring characteristics",
     "not reproduced with this smoothing: no unstable cycle exists"),
    ("kollar_stepan", "With one of the approximate spring characteristics",
     "not reproduced with this smoothing either: no unstable cycle"),
    ("kollar_stepan", "The amplitude of the periodic solution tends to zero",
     "not reproduced: the amplitude shrinks to zero as the smoothing gets coarser, not finer"),
    ("kollar_stepan", "The fixed points lose stability at the smashed line", "no convergence: P_hopf(w)"),
)
"""The negative verdicts that are the studies' findings about the papers, each explained in its summary: (study,
start of the claim, start of the verdict). Each must still be given, so a finding that turns fails too."""


def verdict_problems(study: str, claims: list[dict]) -> list[str]:
    """What is wrong with a study's claims table: a claim whose verdict is negative and not one of its
    :data:`FINDINGS`, or a finding no longer given."""
    findings = [(c, v) for s, c, v in FINDINGS if s == study]
    problems = [f"{study}: the claim {c['claim'][:100]!r} has the verdict {c['verdict']!r}" for c in claims
                if any(word in c["verdict"].lower() for word in NEGATIVE)
                and not any(c["claim"].startswith(fc) and c["verdict"].startswith(fv) for fc, fv in findings)]
    problems += [f"{study}: the finding {fv!r} on the claim {fc!r} is no longer given" for fc, fv in findings
                 if not any(c["claim"].startswith(fc) and c["verdict"].startswith(fv) for c in claims)]
    return problems


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    done = subprocess.run([sys.executable, "-m", "orbits.cli", "reproduce", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=1500)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


@pytest.mark.slow
def test_every_study_writes_its_figures_tables_and_claims(reproduced):
    for study in STUDIES:
        folder = reproduced / study.folder
        for name in study.figures + TABLES[study.name] + (study.summary, f"claims_{study.name}.json"):
            assert (folder / name).exists(), f"{study.name}: {name}"
        claims = json.loads((folder / f"claims_{study.name}.json").read_text())
        assert claims and all(c["claim"] and c["computed"] and c["verdict"] for c in claims)
    timings = json.loads((reproduced / "timings.json").read_text())
    assert set(timings) == {s.name for s in STUDIES}
    assert all(t["returncode"] == 0 and t["quick"] and t["seconds"] > 0 for t in timings.values())


@pytest.mark.slow
def test_no_claim_verdict_turns(reproduced):
    """Every claim's verdict in the quick forms is a positive one or one of the pinned findings."""
    problems = []
    for study in STUDIES:
        problems += verdict_problems(study.name, json.loads((reproduced / study.folder / f"claims_{study.name}.json")
                                                            .read_text(encoding="utf-8")))
    assert not problems, "\n".join(problems)


def test_the_verdict_check_flags_the_studies_negative_verdicts():
    """The fallback verdicts of the studies are flagged, their positive and pinned ones are not."""
    def claims(*rows):
        return [{"claim": c, "computed": "x", "verdict": v} for c, v in rows]

    good = claims(("A claim.", "confirmed"), ("B.", "confirmed: solved exactly, stable"), ("C.", "qualified: a basin"),
                  ("D.", "qualified (see 'Normalisation, checked')"), ("E.", "extended: above α_max"),
                  ("F.", "no: traverses amplify them (k ≈ ½)"), ("G.", "misprinted; the corrected formula is exact"),
                  ("Set 1 (three real roots): every initial condition", "contradicted for con. 3 and con. 4"),
                  ("Section 3.2: the complex pair of set 2 has ω0", "slightly off (a rounding of the roots)"))
    assert verdict_problems("ruderman", good) == []
    for verdict in ("NOT confirmed: see the tables", "not confirmed everywhere", "NOT consistent: see census.csv",
                    "NOT exact", "see appendix_b.csv", "confirmed away from the boundary (see section 1)",
                    "the two flows disagree: see series_orbits.csv", "differs: see series_regions.csv",
                    "not borne out: the count follows the slip time", "does not hold: see fourth_return_map.csv",
                    "not for every set: see fourth_census.csv", "unstable cycles found: see section 5",
                    "continuation failed: x", "contradicted for con. 1"):
        problems = verdict_problems("ruderman", good + claims(("The claim that turned.", verdict)))
        assert problems == [f"ruderman: the claim 'The claim that turned.' has the verdict {verdict!r}"]
    turned = [c if not c["claim"].startswith("Set 1") else {**c, "verdict": "confirmed"} for c in good]
    assert verdict_problems("ruderman", turned) == [
        "ruderman: the finding 'contradicted for con. 3 and con. 4' on the claim 'Set 1 (three real roots)' is no "
        "longer given"]


def _browser():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if path and sync_playwright:
        return path, sync_playwright
    if os.environ.get("ORBITS_REQUIRE_BROWSER"):
        pytest.fail(f"no headless browser: chromium at {path!r}, playwright importable: {sync_playwright is not None}")
    pytest.skip("Debian's chromium or playwright is not installed")


@pytest.mark.slow
def test_the_report_renders_in_a_headless_browser(reproduced):
    path, sync_playwright = _browser()
    report = reproduced / "report.html"
    expected = sum(len(s.figures) for s in STUDIES)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=path, args=["--no-sandbox", "--disable-gpu",
                                                                  "--disable-dev-shm-usage"])
        page = browser.new_page()
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(report.as_uri())
        page.wait_for_load_state("load")
        images = page.eval_on_selector_all(
            "img", "els => els.map(e => ({alt: e.alt, complete: e.complete, w: e.naturalWidth, h: e.naturalHeight}))")
        sections = page.eval_on_selector_all("section h2", "els => els.map(e => e.textContent)")
        missing = page.eval_on_selector_all("figure.missing, p.failed", "els => els.map(e => e.textContent)")
        claims_rows = page.eval_on_selector_all("table.claims tbody tr", "els => els.length")
        title = page.title()
        browser.close()
    assert not errors
    assert "reproduced" in title
    assert len(images) == expected, [i["alt"] for i in images]
    assert all(i["complete"] and i["w"] > 100 and i["h"] > 100 for i in images), images
    assert not missing, missing
    assert len(sections) == len(STUDIES) + 1  # the studies and the run times
    assert claims_rows >= 3 * len(STUDIES)


def test_reproduce_rejects_an_unknown_study(tmp_path, capsys):
    from orbits.cli import main

    assert main(["reproduce", "--out", str(tmp_path), "--only", "shen_wang", "chaos"]) == 2
    assert "unknown studies ['chaos']" in capsys.readouterr().err


def test_a_failed_study_is_shown_with_its_log(tmp_path):
    from orbits.report import Run, render

    log = tmp_path / "logs" / "shen_wang.log"
    log.parent.mkdir()
    log.write_text("Traceback ...\nZeroDivisionError: the reason\n")
    page = render(tmp_path, STUDIES[:1], {"shen_wang": Run("shen_wang", 1, 2.5, True, str(log))})
    assert "FAILED (exit code 1)" in page and "ZeroDivisionError: the reason" in page
    assert "missing figure: fig7.png" in page and "claims file missing" in page
