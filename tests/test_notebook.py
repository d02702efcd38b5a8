"""Notebook display: Orbit, Branch, Curve and Census show a summary table and an inline figure (``_repr_html_``).

Reference: the values in the table are the result's own (period, stops, cycles), and the figure is a PNG.
"""

import base64
import re

import pytest

import orbits
from helpers import relay1
from orbits.models.belt import coulomb_belt


@pytest.fixture(scope="module")
def belt():
    system = coulomb_belt(vb=0.5)
    return system, orbits.find_orbit(system, x0=[0.0, 0.5], mode="stick")


def png_of(html: str) -> bytes:
    found = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", html)
    assert found, html[:300]
    data = base64.b64decode(found.group(1))
    assert data.startswith(b"\x89PNG")
    return data


def test_an_orbit_shows_its_period_stability_and_phase_portrait(belt):
    _, orbit = belt
    page = orbit._repr_html_()
    assert f"{orbit.period:.12g}" in page and "stable" in page and orbit.system.name in page
    png_of(page)


def test_a_branch_and_a_curve_show_their_ends_and_figure(belt):
    _, orbit = belt
    branch = orbits.continuation(orbit, "vb", (0.3, 0.7), progress=False)
    page = branch._repr_html_()
    assert "reached the bound vb = 0.7" in page and f"{len(branch.points)}" in page
    png_of(page)
    grazing = orbits.continuation(orbits.find_orbit(coulomb_belt(vb=0.2, c=0.2), x0=[0.0, 0.2], mode="stick"), "c",
                                  (0.05, 0.6), progress=False)
    event = next(e for e in grazing.events if e.kind == "grazing")
    curve = orbits.continue_event(event, "vb", (0.1, 0.3), max_points=6, progress=False)
    page = curve._repr_html_()
    assert "grazing" in page
    png_of(page)


def test_a_census_shows_what_it_searched_and_found(belt):
    system, _ = belt
    found = orbits.census(system, [([0.0, 0.5], "stick")], reverse=False, progress=False)
    page = found._repr_html_()
    assert "Census of" in page and "cycle 0" in page and "does not exclude" in page
    png_of(page)


def test_text_from_the_model_is_escaped():
    s = relay1(name="<b>bold</b>")
    page = orbits.find_orbit(s, x0=[0.0], mode="up")._repr_html_()
    assert "<b>bold</b>" not in page and "&lt;b&gt;bold&lt;/b&gt;" in page
