"""Hypothesis profiles. `make test` (and CI) uses "ci": derandomized, so the same inputs are drawn on every run and
a run that passed on main passes in a clean clone. `make fuzz` uses "explore": new random inputs every run, to look
for new failures (a fresh clone's random draw found the asymptotic method's division by zero at
phi = 6; each failure found this way is pinned as an @example)."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def blas_cores() -> dict:
    """The OpenBLAS kernel (core type) that numpy's and scipy's own OpenBLAS libraries run with on this machine:
    what `make test-portable` changes with OPENBLAS_CORETYPE."""
    import ctypes
    import glob

    import numpy
    import scipy

    out = {}
    for name, pkg in (("numpy", numpy), ("scipy", scipy)):
        libs = os.path.join(os.path.dirname(os.path.dirname(pkg.__file__)), f"{name}.libs", "libscipy_openblas*.so")
        for path in glob.glob(libs):
            lib = ctypes.CDLL(path)
            for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
                if hasattr(lib, symbol):
                    fn = getattr(lib, symbol)
                    fn.restype = ctypes.c_char_p
                    out[name] = fn().decode()
                    break
    return out


def pytest_report_header(config):
    import platform

    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
               platform.processor()) if os.path.exists("/proc/cpuinfo") else platform.processor()
    return f"cpu: {cpu}; OpenBLAS kernels: {blas_cores() or 'unknown'}"
