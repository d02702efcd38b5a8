"""orbits: periodic orbits of piecewise-linear, hybrid and Filippov systems, exactly.

Model → signature and guess → shooting problem → :class:`Orbit`:

>>> import orbits
>>> sys = orbits.HybridSystem(states=("x", "v"), params={"k": 1.0})
>>> # add_mode / add_event / add_transition / add_sliding_mode, then
>>> # orbit = orbits.find_orbit(sys, x0=[...], mode="...")
"""

from . import blas_threads  # noqa: F401  (first: before NumPy loads its BLAS)
from .branch import Branch, BranchEvent, BranchPoint
from .census import Box, Census, CensusMeasure, Equilibrium, Outcome, census
from .charts import Chart, chart
from .codim2 import Curve, continue_event
from .continuation import Continuation, continuation, resume_branch, switch_branch
from .control import Check, describing_function_check, from_control
from .errors import (
    AdmissibilityError,
    ClusterError,
    Interrupted,
    ModelError,
    NoCycleFound,
    OrbitNotFound,
    OrbitsError,
    SignatureError,
    SimulationError,
    ZenoError,
)
from .events import TestFunction
from .find import find_orbit
from .guess import Guess
from .map_cycles import MapBranch, continue_cycle
from .maps import MapCycle, PiecewiseMap, StroboscopicMap, delayed_feedback, zoh
from .motion import Motion, survey
from .orbit import Orbit
from .periods import PeriodBranch, continue_period
from .shooting import Shooting, ShootingProblem, shooting_problem
from .signature import Segment, Signature
from .simulate import Crossing, Simulation, simulate
from .stops import Stop
from .streaming import BranchFile, stream_branch
from .system import Event, HybridSystem, Mode, SlidingMode, Transition

__all__ = [
    "AdmissibilityError",
    "Branch",
    "BranchFile",
    "BranchEvent",
    "BranchPoint",
    "Box",
    "Census",
    "Check",
    "CensusMeasure",
    "Chart",
    "ClusterError",
    "Continuation",
    "Crossing",
    "Equilibrium",
    "Curve",
    "Event",
    "Guess",
    "Interrupted",
    "HybridSystem",
    "Mode",
    "MapBranch",
    "MapCycle",
    "Motion",
    "ModelError",
    "NoCycleFound",
    "Orbit",
    "OrbitNotFound",
    "OrbitsError",
    "Outcome",
    "PeriodBranch",
    "PiecewiseMap",
    "Segment",
    "Shooting",
    "ShootingProblem",
    "Signature",
    "SignatureError",
    "Simulation",
    "Stop",
    "TestFunction",
    "SimulationError",
    "SlidingMode",
    "StroboscopicMap",
    "Transition",
    "ZenoError",
    "census",
    "chart",
    "continuation",
    "continue_cycle",
    "continue_event",
    "continue_period",
    "resume_branch",
    "delayed_feedback",
    "describing_function_check",
    "from_control",
    "find_orbit",
    "shooting_problem",
    "simulate",
    "stream_branch",
    "survey",
    "switch_branch",
    "zoh",
]

from . import interrupts

interrupts.install()  # Ctrl-C inside a CasADi call is an interrupt, not a failure of the model (orbits.interrupts)
