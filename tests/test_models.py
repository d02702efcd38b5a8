"""The bundled model builders against their defining formulas."""

import casadi as ca
import numpy as np
import pytest

from orbits.models.lure import Plant, deadzone_loop, pwl_loop, saturation_loop


def field(system, mode):
    return ca.Function("f", [system.x, system.p], [system.mode(mode).rhs])


def test_transfer_function_realisation():
    num, den = [2.0, 1.0], [1.0, 3.0, 3.0, 1.0]
    plant = Plant.from_transfer_function(num, den)
    for s in (0.3j, 1.0 + 2.0j, 5.0j):
        G = plant.C @ np.linalg.solve(s * np.eye(3) - plant.A, plant.B)
        assert G == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-12)


@pytest.mark.parametrize("build, N, params", [
    (lambda P: deadzone_loop(P, delta=0.4, k=2.0),
     lambda y: 2.0 * (y - 0.4) if y > 0.4 else (2.0 * (y + 0.4) if y < -0.4 else 0.0), dict(delta=0.4, k=2.0)),
    (lambda P: saturation_loop(P, limit=0.7, k=3.0), lambda y: float(np.clip(3.0 * y, -0.7, 0.7)), dict(limit=0.7, k=3.0)),
])
def test_element_fields(build, N, params):
    plant = Plant.from_transfer_function([1.0], [1.0, 2.0, 1.0, 0.5])
    s = build(plant)
    rng = np.random.default_rng(0)
    for _ in range(30):
        x = rng.standard_normal(3)
        y = plant.C @ x
        c = [-params.get("delta", params.get("limit", 0) / params.get("k", 1)),
             params.get("delta", params.get("limit", 0) / params.get("k", 1))]
        mode = list(s.modes)[int(y > c[0]) + int(y > c[1])]
        f = np.array(field(s, mode)(x, s.param_values())).ravel()
        np.testing.assert_allclose(f, plant.A @ x - plant.B * N(y), atol=1e-14)


def test_general_element_of_shen_and_wang():
    """N(y) = k_i + γ_i y on c_{i-1} ≤ y ≤ c_i, with jumps: a relative-degree-one plant gets sliding modes."""
    plant = Plant.from_transfer_function([1.0, 1.0], [1.0, 2.0, 2.0])
    s = pwl_loop(plant, [-1.0, 0.5], [0.5, 1.0, 2.0], [-1.0, 0.0, 0.3])
    assert set(s.sliding_modes) == {"slide1", "slide2"}  # N jumps at both breakpoints
    x = np.array([0.2, 0.1])
    y = plant.C @ x
    f = np.array(field(s, "r1")(x, s.param_values())).ravel()
    np.testing.assert_allclose(f, plant.A @ x - plant.B * (0.0 + 1.0 * y), atol=1e-14)
    continuous = pwl_loop(plant, [0.0], [1.0, 2.0], [0.0, 0.0])
    assert not continuous.sliding_modes and {"up", "down"} <= set(continuous.events)


@pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")  # scipy, on the leading zero of num
@pytest.mark.parametrize("num, den", [([1.0], [1, 3, 3, 1]), ([2.0, 1.0], [1, 2, 5, 4]), ([0, 1.0], [1.0, 2.0, 1.0]),
                                      ([1.0, -3.0], [2.0, 0.0, 1.0, 0.5])])
def test_the_plant_realisation_is_scipys_controller_canonical_form(num, den):
    """Plant.from_transfer_function builds the realisation itself (scipy.signal costs 0.3 s to import)."""
    from scipy import signal

    plant = Plant.from_transfer_function(num, den)
    A, B, C, _ = signal.tf2ss(num, den)
    np.testing.assert_allclose(plant.A, A, rtol=1e-15)
    np.testing.assert_allclose(plant.B.ravel(), B.ravel(), rtol=1e-15)
    np.testing.assert_allclose(plant.C.ravel(), C.ravel(), rtol=1e-15)
