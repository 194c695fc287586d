"""The analysis layer: what a profile measures (amplitude, envelope fit, decay length, wavenumber, the
force along the rod), physical units, and a finite straight rod's threshold by linear theory. Pure NumPy (and
SciPy); it knows nothing of the methods that made the profile."""
from . import threshold, units
from .profile import *  # noqa: F401,F403
from .profile import __all__ as _profile_all

__all__ = list(_profile_all) + ["threshold", "units"]
