import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: see orbits/__init__.py

from hypothesis import HealthCheck, Phase, settings  # noqa: E402

# Property tests: "ci" (the default, seeded and short) and "long" (run by
# `python -m pytest -m slow tests/test_properties.py --hypothesis-profile=long -s`; the module is in the slow tier).
# no shrinking: a failure is reported as drawn (shrinking a slow test takes many minutes), and the tallies
# count each drawn system once
_common = dict(deadline=None, database=None, derandomize=True, print_blob=True,
               phases=(Phase.explicit, Phase.reuse, Phase.generate),
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large])
settings.register_profile("ci", max_examples=24, **_common)
settings.register_profile("long", max_examples=400, **_common)
settings.load_profile(os.environ.get("ORBITS_HYPOTHESIS_PROFILE", "ci"))
