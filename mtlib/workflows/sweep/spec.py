"""The spec of a sweep: its grid of points, the fixed parameters, the method and its options, validated.

:class:`SweepSpec` holds what to sweep and refuses, with a ValueError saying what to change, anything
a sweep cannot run: unknown parameters or options, bad axes (lists or ``linspace``/``geomspace``
ranges), more than :data:`MAX_POINTS` points, a name that could not name a directory. Its points
are the Cartesian product of the axes; along ``warm_axis`` they form the chains of warm starts.
"""
from __future__ import annotations

import itertools
import math
import re
import reprlib
from dataclasses import asdict, dataclass, field

from ...model.params import PARAMETER_FIELDS
from ...model.scene import SCENE_FIELDS

#: the parameters of mtlib.solve a sweep point may set (everything else is a solver option)
POINT_PARAMETERS = PARAMETER_FIELDS + ("tol",)
#: the most points a sweep (and any one axis) may have: 1e5 records are ~1 GB of JSON at most, and a
#: `{"linspace": [a, b, 1e9]}` is refused before it allocates 7.5 GB
MAX_POINTS = 100_000
#: a sweep's name: also the directory of its records under results/sweeps/, so no separators, no "..",
#: no leading dot
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 80


def short(value) -> str:
    """``repr(value)`` abbreviated (long strings, lists and nesting cut with "..."): an error message stays
    one short line."""
    return _REPR.repr(value)


def warm_start(method: str):
    """function(previous record) -> extra keyword arguments for the next point of a chain, or None (the
    method's own ``warm_start`` from the registry)."""
    from ...methods import registry

    warm = registry.get(method).warm_start
    return None if warm is None else (lambda rec: warm(rec["result"]["info"]))


@dataclass
class SweepSpec:
    """What to sweep: ``grid`` axis -> values (Cartesian product, first axis slowest; at most
    :data:`MAX_POINTS` points), ``fixed`` parameters for every point, ``method``, solver ``options``
    (e.g. ``points_per_wavelength``), ``warm_axis`` (an axis of ``grid`` or None), ``chunk_size``
    (points of a chain per task sent to a pool or a cluster; in-process each task is one point) and
    ``name`` (:data:`NAME_PATTERN`: the directory of the records under results/sweeps/).
    Anything else is refused with a ValueError saying what to change.

    >>> SweepSpec(grid={"eta": [1, 2]}, fixed={"phi": 2.5, "eps": 0.01}).points()
    [{'phi': 2.5, 'eps': 0.01, 'eta': 1.0}, {'phi': 2.5, 'eps': 0.01, 'eta': 2.0}]
    >>> SweepSpec(grid={"eta": [1, 2]}, fixed={"phi": 2.5, "epsilon": 0.01})
    Traceback (most recent call last):
    ...
    ValueError: sweep parameter 'epsilon' is unknown; allowed: ['eps', 'eta', 'far_end', 'geometric', 'length', 'medium', 'phi', 'profile', 'stretch_modulus', 'tol', 'us']
    """

    grid: dict
    fixed: dict = field(default_factory=dict)
    method: str | None = None
    options: dict = field(default_factory=dict)
    warm_axis: str | None = None
    chunk_size: int = 4
    name: str = "sweep"

    def __post_init__(self):
        from ...methods import registry

        if self.method is None:  # the cheapest interactive method: a sweep of thousands of points stays quick
            self.method = next(m.name for m in registry.methods() if m.interactive)
        if not isinstance(self.name, str) or not NAME_PATTERN.fullmatch(self.name):
            raise ValueError(f"sweep name={short(self.name)} is not allowed; allowed: 1 to 100 letters, digits, "
                             f"'.', '_' or '-', starting with a letter or digit (it names the output directory)")
        if not isinstance(self.grid, dict) or not self.grid:
            raise ValueError(f"sweep grid={short(self.grid)} must be a non-empty mapping axis -> values")
        if not isinstance(self.fixed, dict):
            raise ValueError(f"sweep fixed={short(self.fixed)} must be a mapping parameter -> value")
        allowed = POINT_PARAMETERS + SCENE_FIELDS + self._own_parameters()  # a scene's field is an axis too
        for key in list(self.grid) + list(self.fixed):
            if key not in allowed:
                raise ValueError(f"sweep parameter {short(key)} is unknown; allowed: {sorted(allowed)}")
        self.grid = {k: _axis_values(k, v) for k, v in self.grid.items()}
        _check_grid_size(self.grid)
        both = set(self.grid) & set(self.fixed)
        if both:
            raise ValueError(f"sweep parameters {sorted(both)} are both on the grid and fixed; give each once")
        if not isinstance(self.method, str) or self.method not in registry.names():
            raise ValueError(f"sweep method={short(self.method)} is unknown; allowed: {registry.names()}")
        self._check_run_fields()

    def _own_parameters(self) -> tuple:
        """The own parameters of the spec's media (a medium's parameter can be fixed or a sweep axis)."""
        from ...model import parse

        media = self.grid.get("medium", [self.fixed.get("medium", "quartic")])
        if not isinstance(media, (list, tuple)):
            return ()
        names = []
        for m in media:
            try:
                names += [n for n in parse(m).own_parameters if n not in names]
            except ValueError:  # a bad medium is refused point by point, with the parser's reason
                continue
        return tuple(names)

    def _check_run_fields(self):
        """``options``, ``warm_axis`` and ``chunk_size``: a ValueError saying what to change."""
        if not isinstance(self.options, dict):
            raise ValueError(f"sweep options={short(self.options)} must be a mapping")
        twice = sorted(set(self.options) & (set(self.grid) | set(self.fixed)))
        if twice:
            raise ValueError(f"sweep options {twice} are also point parameters (grid or fixed); give each once")
        clash = sorted(k for k in self.options if k in POINT_PARAMETERS or k == "method")
        if clash:
            raise ValueError(f"sweep options {clash} are not solver options; give point parameters in "
                             f"'fixed' or 'grid' and the method as 'method'")
        if self.warm_axis is not None and (not isinstance(self.warm_axis, str) or self.warm_axis not in self.grid):
            raise ValueError(f"sweep warm_axis={short(self.warm_axis)} is not an axis of the grid; allowed: "
                             f"{sorted(self.grid)} or null")
        if not (isinstance(self.chunk_size, int) and not isinstance(self.chunk_size, bool) and self.chunk_size >= 1):
            raise ValueError(f"sweep chunk_size={short(self.chunk_size)} is out of range; allowed: an integer >= 1")

    def _check_option_names(self):
        """Refuse an ``options`` name the method does not take, once, before any point is solved (each point
        would be refused the same way; called by :func:`run`): for a method whose ``run`` lists its keywords,
        those, the scene's and the media's own parameters; for one of mtlib's that takes ``**options``, every
        option any method of mtlib takes (:func:`mtlib.methods.registry.option_names`; the method refines it
        point by point); a method registered from outside with ``**options`` checks its own."""
        import inspect

        from ...methods import registry
        from ...model.scene import SCENE_KEYWORDS

        bad = sorted(short(k) for k in self.options if not isinstance(k, str))
        if bad:
            raise ValueError(f"sweep options {bad} must be named by strings")
        m = registry.get(self.method)
        try:
            params = inspect.signature(m.run).parameters.values()
        except (TypeError, ValueError):  # pragma: no cover - a builtin: it checks its own
            return
        allowed = set(SCENE_KEYWORDS) | set(self._own_parameters())
        allowed |= {p.name for p in params if p.kind is p.KEYWORD_ONLY and not p.name.startswith("_")} - {"tol"}
        if any(p.kind is p.VAR_KEYWORD for p in params):
            if not (getattr(m.run, "__module__", None) or "").startswith("mtlib."):
                return
            allowed |= set(registry.option_names()) - set(POINT_PARAMETERS) - {"method"}
        unknown = sorted(k for k in self.options if k not in allowed)
        if unknown:
            raise ValueError(f"sweep options {short(unknown)} are unknown for method {self.method!r}; "
                             f"allowed: {sorted(allowed)}")

    def points(self) -> list[dict]:
        """Every point's parameters (fixed ones first), in grid order."""
        axes = list(self.grid)
        return [dict(self.fixed, **dict(zip(axes, combo))) for combo in itertools.product(*self.grid.values())]

    def chains(self) -> list[list[int]]:
        """Indices of the points grouped into warm-start chains, each ordered along ``warm_axis``.

        Without warm starts (or for a method that has none) every point is its own chain.
        """
        pts = self.points()
        if self.warm_axis is None or warm_start(self.method) is None:
            return [[i] for i in range(len(pts))]
        others = [a for a in self.grid if a != self.warm_axis]
        groups: dict = {}
        for i, p in enumerate(pts):
            groups.setdefault(tuple(p[a] for a in others), []).append(i)
        return list(groups.values())

    def to_dict(self) -> dict:
        """The fields as a plain dict (what spec.json holds)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "SweepSpec":
        """From the JSON spec format: like the fields, axis values as lists or
        ``{"linspace": [a, b, n]}`` / ``{"geomspace": [a, b, n]}``."""
        if not isinstance(data, dict):
            raise ValueError(f"a sweep spec must be a JSON object, got {type(data).__name__}")
        known = {"grid", "fixed", "method", "options", "warm_axis", "chunk_size", "name", "workers"}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"sweep spec keys {sorted(unknown)} are unknown; allowed: {sorted(known)}")
        if "grid" not in data:
            raise ValueError("sweep spec needs 'grid': {axis: [values] | {'linspace'|'geomspace': [a, b, n]}}")
        return cls(**{k: v for k, v in data.items() if k != "workers"})


def _axis_values(name, values) -> list:
    """An axis as a list of plain values (numbers as floats), at most :data:`MAX_POINTS` of them."""
    if isinstance(values, dict):
        values = _range_axis(name, values)
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ValueError(f"sweep axis {name}={short(values)} must be a list of values")
    values = list(itertools.islice(values, MAX_POINTS + 1))
    if len(values) > MAX_POINTS:
        raise ValueError(f"sweep axis {name} has more than {MAX_POINTS} values; allowed: at most {MAX_POINTS} "
                         f"points in a sweep (split it into several sweeps)")
    try:
        values = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in values]
    except OverflowError:
        raise ValueError(f"sweep axis {name} has an integer too large for a double") from None
    if not values:
        raise ValueError(f"sweep axis {name} has no values")
    return values


def _range_axis(name, spec: dict) -> list:
    """``{"linspace"|"geomspace": [a, b, n]}`` as a list: finite numbers a, b and a whole n in [1, MAX_POINTS]."""
    import numpy as np

    if len(spec) != 1 or next(iter(spec)) not in ("linspace", "geomspace"):
        raise ValueError(f"sweep axis {name}={short(spec)}: give a list or {{'linspace'|'geomspace': [a, b, n]}}")
    kind, args = next(iter(spec.items()))
    usage = f"sweep axis {name}={short(spec)}: give [a, b, n] with finite numbers a, b and a whole number n"
    if not isinstance(args, (list, tuple)) or len(args) != 3 \
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in args):
        raise ValueError(usage)
    try:
        a, b, n = (float(x) for x in args)
    except OverflowError:
        raise ValueError(usage) from None
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(n) and n == int(n)):
        raise ValueError(usage)
    if not 1 <= n <= MAX_POINTS:
        raise ValueError(f"sweep axis {name}={short(spec)} asks for {n:g} points; allowed: 1 to {MAX_POINTS} "
                         f"(a sweep holds at most {MAX_POINTS} points: lower n or split the sweep)")
    if kind == "geomspace" and not a * b > 0:
        raise ValueError(f"sweep axis {name}={short(spec)}: a geomspace needs a and b non-zero and of one sign")
    with np.errstate(all="ignore"):
        values = getattr(np, kind)(a, b, int(n))
    if not np.all(np.isfinite(values)):
        raise ValueError(f"sweep axis {name}={short(spec)}: the values overflow a double; give a smaller range")
    return [float(v) for v in values]


def _check_grid_size(grid: dict) -> None:
    """Refuse a grid of more than :data:`MAX_POINTS` points (the Cartesian product of its axes)."""
    total = math.prod(len(v) for v in grid.values())
    if total > MAX_POINTS:
        sizes = " x ".join(f"{k} {len(v)}" for k, v in grid.items())
        raise ValueError(f"sweep grid has {total} points ({sizes}); allowed: at most {MAX_POINTS} "
                         f"(use fewer values or split the sweep)")
