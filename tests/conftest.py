"""Hypothesis profiles. `make test` (and CI) uses "ci": derandomized, so the same inputs are drawn on every run and
a run that passed on main passes in a clean clone. `make fuzz` uses "explore": new random inputs every run, to look
for new failures (a fresh clone's random draw found the asymptotic method's division by zero at
phi = 6; each failure found this way is pinned as an @example)."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
