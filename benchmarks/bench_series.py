"""Shen & Wang's series (orbits.series) against the matrix exponential: one affine segment of the hunting
cycle summed with the paper's ten-digit truncation (NumPy) against SciPy's expm, and the whole find_orbit
with ``affine_flow="series"`` against the default flow."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from common import Row, per_call

import orbits
from orbits import series
from orbits.functions import functions_of
from orbits.models.shen_wang import at_rest, shen_wang

PARAMS = {"alpha": 0.05, "eta": 0.1}


def _system(flow: str) -> orbits.HybridSystem:
    s = shen_wang(name=f"sw_bench_{flow}")
    s.affine_flow = flow
    return s


def run() -> list[Row]:
    systems = {flow: _system(flow) for flow in ("expm", "series")}
    x0, mode = at_rest(systems["expm"], params=PARAMS)
    orbit = orbits.find_orbit(systems["expm"], x0=x0, mode=mode, params=PARAMS)
    k = next(i for i, s in enumerate(orbit.signature) if s.mode == "slip_charge")
    x, T = orbit.states[k], float(orbit.durations[k])
    A, b = (np.array(m) for m in functions_of(systems["expm"]).affine_parts("slip_charge")(orbit.p))
    M = np.zeros((b.size + 1, b.size + 1))
    M[:-1, :-1], M[:-1, -1] = A, b
    z = np.append(x, 1.0)
    terms = series.series_solution(A, b, x, T).terms

    def find(flow: str):
        return lambda: orbits.find_orbit(systems[flow], x0=x0, mode=mode, params=PARAMS)

    return [
        Row("series: one slip segment, ten-digit rule (NumPy)", per_call(lambda: series.series_solution(A, b, x, T)),
            per_call(lambda: sla.expm(M * T) @ z), "scipy.linalg.expm", note=f"{terms} terms"),
        Row("find_orbit hunting cycle, affine_flow='series'", per_call(find("series"), repeat=3),
            per_call(find("expm"), repeat=3), "same, matrix-exponential flow"),
    ]
