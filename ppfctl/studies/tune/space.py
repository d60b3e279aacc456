"""The search spaces of ``ppfctl tune``: the quantities that act on the proposed
controller's loop and their decoding into its parameters (:class:`SearchSpace`),
or a user's bounds on any controller's named parameters (:class:`ParameterSpace`).

Parametrisation
---------------
Near zero error the transformation of eq. (12) is linear,
:math:`\\varepsilon_i \\approx c\\,\\xi_i/\\delta = c\\,e_i/(\\delta\\rho_i)` with
:math:`c = 2` (:math:`c = 1` for ``transform="exact"``), so each step is a
linear gain on its error inside a barrier at :math:`|e_i| = \\delta\\rho_i`.
The search therefore works in the quantities that act on the loop
(:data:`SPACE`, every one on a log10 scale):

* ``K1, K2, K3`` -- the linear gains :math:`u_1 \\approx -K_1 e_1`,
  :math:`u_2 \\approx -K_2 e_2`, :math:`u \\approx -K_3 e_3` at the funnel
  limits (``k1 = K1 w1 / c``, ``k2 = K2 w2 theta / c`` with eq. 16's
  :math:`1/\\theta`, ``k3 = K3 w3 theta / c``);
* ``w1, w2, w3`` -- the funnel half-widths :math:`\\delta\\rho_{i\\infty}`. The
  funnels are symmetric with :math:`\\delta_L = \\delta_U = 1`: for a symmetric
  funnel :math:`\\varepsilon` depends on :math:`e/(\\delta\\rho)` only, so
  :math:`\\delta` is redundant with :math:`\\rho` and is not searched;
* ``r`` -- :math:`\\rho_{i0}/\\rho_{i\\infty}` and ``l`` -- the rate
  :math:`l_i`, shared by the three funnels (from rest on a random road the
  errors start at zero and the transient matters little; two numbers instead
  of six keep the search small). Where Theorem 1's initial condition needs a
  wider start, :math:`\\rho_{i0}` is raised to :math:`|e_i(0)|/\\xi_0` with
  :data:`XI0` = 0.5, step by step (:math:`e_{i+1}(0)` depends on
  :math:`\\rho_{i0}`), so every candidate satisfies it by construction.

Any other controller
--------------------
:class:`ParameterSpace` searches the named parameters of a controller's
:class:`~ppfctl.loop.registry.ControllerSpec` (``controller.c_sky`` of the
skyhook, ``controller.q_tyre`` of the LQR family, a user's kernel
parameters) between a user's bounds, each on a linear or log10 scale; a
candidate's values are its overrides.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ...loop.registry import ControllerSpec
from ...params.model import ControllerParams
from ...params.scenario import Scenario

__all__ = ["Dimension", "SPACE", "XI0", "SCALES", "SearchSpace", "ParameterSpace",
           "as_space", "decode", "encode"]


@dataclass(frozen=True)
class Dimension:
    """One searched quantity, on a log10 scale between `low` and `high`."""

    name: str
    low: float
    high: float
    unit: str
    doc: str


#: The searched quantities and their default bounds (see the module docstring).
SPACE = (
    Dimension("K1", 1e-2, 1e3, "1/s", "linear gain of step 1, u1 = -K1 e1"),
    Dimension("K2", 1e-1, 1e4, "1", "linear gain of step 2, u2 = -K2 e2"),
    Dimension("K3", 1e2, 1e6, "N s/m", "linear gain of step 3, u = -K3 e3"),
    Dimension("w1", 1e-5, 0.08, "m", "half-width of funnel 1 (at most the stroke limit)"),
    Dimension("w2", 1e-4, 10.0, "m/s", "half-width of funnel 2"),
    Dimension("w3", 1e-3, 100.0, "m/s", "half-width of funnel 3"),
    Dimension("r", 1.0, 100.0, "1", "rho_i0 / rho_i_inf of all funnels"),
    Dimension("l", 0.1, 30.0, "1/s", "rate l_i of all funnels"),
)
_DIMS = {d.name: d for d in SPACE}

#: Largest :math:`|\\xi_i(0)|/\\delta` a decoded candidate starts with.
XI0 = 0.5


def _fail(name: str, value: Any, rule: str) -> None:
    raise ValueError(f"{name} = {value!r} is invalid: must be {rule}")


# --------------------------------------------------------------------------
# Search space, encoding and decoding
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class SearchSpace:
    """The searched dimensions of :data:`SPACE`, some fixed or re-bounded.

    Parameters
    ----------
    fixed : mapping of str to float
        Quantities held at a value (``{"r": 1.0, "l": 1.0}``).
    bounds : mapping of str to (low, high)
        Other bounds for searched quantities (both > 0, low < high).

    Examples
    --------
    >>> from ppfctl.studies.tune.space import SearchSpace
    >>> s = SearchSpace(fixed={"r": 1.0, "l": 1.0})
    >>> s.names
    ('K1', 'K2', 'K3', 'w1', 'w2', 'w3')
    >>> s.values(s.x_of({"K1": 10, "K2": 1e3, "K3": 1e4, "w1": 0.1, "w2": 10,
    ...                  "w3": 100}))["K3"]
    10000.0
    """

    fixed: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, tuple] = field(default_factory=dict)

    def __post_init__(self) -> None:
        fixed = {str(k): float(v) for k, v in dict(self.fixed).items()}
        bounds = {str(k): (float(v[0]), float(v[1])) for k, v in dict(self.bounds).items()}
        for k, v in fixed.items():
            if k not in _DIMS:
                _fail("fix", k, "one of " + ", ".join(_DIMS))
            if not (math.isfinite(v) and v > 0):
                _fail(f"fix {k}", v, "a finite number > 0 (the scale is logarithmic)")
        for k, (lo, hi) in bounds.items():
            if k not in _DIMS:
                _fail("bound", k, "one of " + ", ".join(_DIMS))
            if k in fixed:
                _fail(f"bound {k}", (lo, hi), "left out: the quantity is fixed")
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                _fail(f"bound {k}", (lo, hi), "finite with 0 < low < high")
        if len(fixed) == len(SPACE):
            _fail("fix", sorted(fixed), "leaving at least one quantity to search")
        object.__setattr__(self, "fixed", dict(sorted(fixed.items())))
        object.__setattr__(self, "bounds", dict(sorted(bounds.items())))

    @property
    def names(self) -> tuple[str, ...]:
        """Searched quantities, in :data:`SPACE` order."""
        return tuple(d.name for d in SPACE if d.name not in self.fixed)

    def log_bounds(self) -> list[tuple[float, float]]:
        """log10 bounds of the searched quantities (differential evolution's box)."""
        out = []
        for n in self.names:
            lo, hi = self.bounds.get(n, (_DIMS[n].low, _DIMS[n].high))
            out.append((math.log10(lo), math.log10(hi)))
        return out

    def values(self, x: Sequence[float]) -> dict:
        """All quantities by name from a point `x` (log10 of the searched ones)."""
        if len(x) != len(self.names):
            _fail("x", list(x), f"{len(self.names)} numbers ({', '.join(self.names)})")
        out = dict(self.fixed)
        out.update({n: float(10.0 ** float(v)) for n, v in zip(self.names, x)})
        return {d.name: out[d.name] for d in SPACE}

    def x_of(self, values: Mapping[str, float]) -> np.ndarray:
        """The point of `values` (inverse of :meth:`values`)."""
        return np.array([math.log10(values[n]) for n in self.names])

    #: Label and description of the set the tuned one is compared with (the
    #: printed set of the scenario's :class:`~ppfctl.params.model.ControllerParams`).
    untuned = ("paper", "the paper's set")

    def box(self) -> list[tuple[float, float]]:
        """Differential evolution's box (:meth:`log_bounds`)."""
        return self.log_bounds()

    def overrides(self, values: Mapping[str, float], scenarios: Sequence[Scenario]) -> dict:
        """The overrides of a candidate (:func:`decode`)."""
        return decode(values, scenarios)

    @staticmethod
    def fits(spec: ControllerSpec) -> bool:
        """Whether these quantities describe `spec`'s parameters (see :meth:`check`)."""
        return "theorem1" in spec.verifications

    def check(self, spec: ControllerSpec, scenarios: Sequence[Scenario]) -> None:
        """Refuse a controller these quantities do not describe.

        They decode into :class:`~ppfctl.params.model.ControllerParams`, the
        gains and funnels of a controller Theorem 1 covers (``"theorem1"`` in
        its ``verifications``); the scenarios must share the readings that
        decoding depends on.
        """
        if not self.fits(spec):
            _fail("controller", spec.name, "a controller of Theorem 1's gains and funnels "
                  "to search K1..K3, w1..w3, r, l; give a ParameterSpace of its "
                  "parameters (" + (", ".join(f"controller.{k}" for k in spec.parameters)
                                    or "it has none") + ")")
        _readings(scenarios)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"fixed": dict(self.fixed),
                "bounds": {n: list(self.bounds.get(n, (_DIMS[n].low, _DIMS[n].high)))
                           for n in self.names}}


#: Scales of a :class:`ParameterSpace` dimension (searched on the value or its log10).
SCALES = ("linear", "log")

_PREFIX = "controller."


def _key(name: Any) -> str:
    """``controller.<name>`` of a parameter named with or without the prefix."""
    name = str(name)
    return name if name.startswith(_PREFIX) else _PREFIX + name


@dataclass(frozen=True)
class ParameterSpace:
    """A search over named parameters of a controller's spec.

    Parameters
    ----------
    bounds : mapping of str to (low, high) or (low, high, scale)
        Searched parameters, keys ``controller.<name>`` (the prefix may be
        left out) of the controller's
        ``ppfctl.loop.registry.ControllerSpec.parameters``; `scale` is
        ``"linear"`` (default) or ``"log"`` (searched on log10, needs low > 0).
    fixed : mapping of str to float
        Parameters held at a value other than the spec's default.

    Raises
    ------
    ValueError
        A bound that is not finite with low < high, an unknown scale, a log
        scale with low <= 0, a parameter both fixed and searched, or no bound.
        The names are checked against a spec by :meth:`check`.

    Examples
    --------
    >>> from ppfctl.loop.registry import get_controller
    >>> from ppfctl.studies.tune.space import ParameterSpace
    >>> s = ParameterSpace({"c_sky": (500.0, 5000.0, "log")})
    >>> s.names
    ('controller.c_sky',)
    >>> s.values([3.0])
    {'controller.c_sky': 1000.0}
    >>> s.check(get_controller("skyhook"), [])
    >>> ParameterSpace({"c_gnd": (0.0, 1.0)}).check(get_controller("skyhook"), [])
    Traceback (most recent call last):
    ...
    ValueError: bound = 'controller.c_gnd' is invalid: must be a parameter of controller 'skyhook': controller.c_sky
    """

    bounds: Mapping[str, tuple]
    fixed: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        bounds = {}
        for k, v in dict(self.bounds).items():
            key = _key(k)
            v = tuple(v) if isinstance(v, (tuple, list)) else (v,)
            if len(v) not in (2, 3):
                _fail(f"bound {key}", v, "(low, high) or (low, high, scale)")
            scale = v[2] if len(v) == 3 else "linear"
            if scale not in SCALES:
                _fail(f"bound {key} scale", scale, "one of " + ", ".join(SCALES))
            try:
                lo, hi = float(v[0]), float(v[1])
            except (TypeError, ValueError):
                _fail(f"bound {key}", v, "two numbers low, high")
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                _fail(f"bound {key}", (lo, hi), "finite with low < high")
            if scale == "log" and lo <= 0:
                _fail(f"bound {key}", (lo, hi), "> 0 on a log scale")
            bounds[key] = (lo, hi, scale)
        fixed = {}
        for k, v in dict(self.fixed).items():
            key = _key(k)
            if key in bounds:
                _fail(f"fix {key}", v, "left out: the parameter is searched")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                _fail(f"fix {key}", v, "a finite number")
            fixed[key] = float(v)
        if not bounds:
            _fail("bound", {}, "at least one searched parameter")
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "fixed", dict(sorted(fixed.items())))

    #: Label and description of the set the tuned one is compared with.
    untuned = ("default", "its default set")

    @property
    def names(self) -> tuple[str, ...]:
        """Searched parameters (``controller.<name>``), in the order given."""
        return tuple(self.bounds)

    def box(self) -> list[tuple[float, float]]:
        """Differential evolution's box: the bounds, log10 of those on a log scale."""
        return [(math.log10(lo), math.log10(hi)) if s == "log" else (lo, hi)
                for lo, hi, s in self.bounds.values()]

    def values(self, x: Sequence[float]) -> dict:
        """Fixed and searched parameters by key from a point `x` of :meth:`box`."""
        if len(x) != len(self.names):
            _fail("x", list(x), f"{len(self.names)} numbers ({', '.join(self.names)})")
        out = dict(self.fixed)
        for (k, (_, _, s)), v in zip(self.bounds.items(), x):
            out[k] = float(10.0 ** float(v)) if s == "log" else float(v)
        return out

    def x_of(self, values: Mapping[str, float]) -> np.ndarray:
        """The point of `values` (inverse of :meth:`values`)."""
        return np.array([math.log10(values[k]) if s == "log" else float(values[k])
                         for k, (_, _, s) in self.bounds.items()])

    def overrides(self, values: Mapping[str, float], scenarios: Sequence[Scenario]) -> dict:
        """The overrides of a candidate: its values."""
        return dict(values)

    def check(self, spec: ControllerSpec, scenarios: Sequence[Scenario]) -> None:
        """Refuse a name that is not one of `spec`'s parameters, or a bound its rules refuse.

        Each end of each bound and each fixed value is made into a copy of
        the spec (:meth:`~ppfctl.loop.registry.ControllerSpec.with_parameters`),
        so the spec's own check names a value its law cannot take.
        """
        valid = ", ".join(_PREFIX + k for k in spec.parameters) or "it has none"
        for what, keys in (("bound", self.bounds), ("fix", self.fixed)):
            for k in keys:
                if k[len(_PREFIX):] not in spec.parameters:
                    _fail(what, k, f"a parameter of controller {spec.name!r}: {valid}")
        for k, (lo, hi, _) in self.bounds.items():
            for v in (lo, hi):
                spec.with_parameters(self.fixed | {k: v})

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"fixed": dict(self.fixed),
                "bounds": {k: list(v) for k, v in self.bounds.items()}}


def as_space(space: Any) -> "SearchSpace | ParameterSpace":
    """A search space from a :class:`SearchSpace`, a :class:`ParameterSpace` or
    a mapping of bounds (``{"controller.c_sky": (500, 5000, "log")}``)."""
    if isinstance(space, (SearchSpace, ParameterSpace)):
        return space
    if isinstance(space, Mapping):
        return ParameterSpace(bounds=space)
    _fail("space", space, "a SearchSpace, a ParameterSpace or a mapping of bounds "
          "name -> (low, high[, scale])")


def _slope(c: ControllerParams) -> float:
    """:math:`d\\varepsilon/d\\xi` at zero for :math:`\\delta = 1`: 2 for eq. (12), 1 exact."""
    return 1.0 if c.transform == "exact" else 2.0


def _readings(scenarios: Sequence[Scenario]) -> tuple[float, float, float]:
    """``(c, theta, step-2 factor)``, which every scenario of a set must share."""
    first = scenarios[0]
    for scn in scenarios[1:]:
        a, b = first.controller, scn.controller
        if (a.transform, a.u2_form) != (b.transform, b.u2_form) or \
                scn.theta_nominal != first.theta_nominal:
            _fail("scenarios", [s.name for s in scenarios], "alike in controller.transform, "
                  "controller.u2_form and the nominal mass (one controller serves them all)")
    c = first.controller
    theta = first.theta_nominal
    return _slope(c), theta, (theta if c.u2_form == "eq16" else 1.0)


def decode(values: Mapping[str, float], scenarios: Sequence[Scenario]) -> dict:
    """Controller overrides of a candidate; Theorem 1's initial condition holds by construction.

    Parameters
    ----------
    values : mapping
        ``K1, K2, K3, w1, w2, w3, r, l`` (:data:`SPACE`).
    scenarios : sequence of Scenario
        The roads the controller must serve; their initial states decide where
        :math:`\\rho_{i0}` has to be raised above ``r * w_i`` (to
        :math:`\\max|e_i(0)|/\\xi_0`, :data:`XI0`).

    Returns
    -------
    dict
        ``controller.k1..k3`` and ``controller.ppf{i}.*`` (symmetric, delta 1).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.space import decode
    >>> v = dict(K1=10.0, K2=1e3, K3=1e4, w1=0.1, w2=10.0, w3=100.0, r=1.0, l=1.0)
    >>> ov = decode(v, [paper_scenario("random")])
    >>> ov["controller.k1"], ov["controller.ppf1.rho_inf"]
    (0.5, 0.1)
    >>> decode(v, [paper_scenario("bump")])["controller.ppf1.rho0"]   # |e1(0)| = 0.06
    0.12
    """
    from ...analysis.verify import initial_conditions

    c, theta, s2 = _readings(scenarios)
    w = (values["w1"], values["w2"], values["w3"])
    ov: dict = {"controller.k1": values["K1"] * w[0] / c,
                "controller.k2": values["K2"] * w[1] * s2 / c,
                "controller.k3": values["K3"] * w[2] * theta / c}
    for i, wi in enumerate(w, start=1):
        p = f"controller.ppf{i}."
        ov.update({p + "rho0": values["r"] * wi, p + "rho_inf": wi, p + "l": values["l"],
                   p + "delta_L": 1.0, p + "delta_U": 1.0, p + "lower_rho0": None,
                   p + "lower_rho_inf": None, p + "lower_l": None})
    # e_i(0) depends on the funnels before step i only, so fixing rho_i0 in step
    # order settles every step
    for i in range(3):
        rows = [initial_conditions(s.with_overrides(ov))[i] for s in scenarios]
        e0 = max(r["rhs"] for r in rows)
        key = f"controller.ppf{i + 1}.rho0"
        ov[key] = max(ov[key], e0 / XI0)
    return ov


def encode(controller: ControllerParams, theta: float) -> dict:
    """The :data:`SPACE` values of a controller (inverse of :func:`decode`).

    Parameters
    ----------
    controller : ControllerParams
        Symmetric funnels (:math:`\\delta_L = \\delta_U`) sharing one rate.
    theta : float
        :math:`1/m_s` the controller uses (``Scenario.theta_nominal``).

    Returns
    -------
    dict
        ``K1..K3, w1..w3, r`` (the smallest :math:`\\rho_{i0}/\\rho_{i\\infty}`:
        :func:`decode` only ever raises a start) and ``l``.

    Raises
    ------
    ValueError
        A funnel the parametrisation cannot represent (asymmetric, or rates
        that differ between steps).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.space import decode, encode
    >>> scn = paper_scenario("random")
    >>> v = dict(K1=10.0, K2=1e3, K3=1e4, w1=0.1, w2=10.0, w3=100.0, r=2.0, l=1.0)
    >>> tuned = scn.with_overrides(decode(v, [scn]))
    >>> encode(tuned.controller, scn.theta_nominal) == v
    True
    >>> encode(paper_scenario("bump").controller, 1 / 240)
    Traceback (most recent call last):
    ...
    ValueError: controller.ppf1 = 'lower funnel (0.0001, 0.0001, 0.0)' is invalid: must be symmetric (no lower funnel, delta_L == delta_U)
    """
    fs = controller.ppfs()
    for i, f in enumerate(fs, start=1):
        if f.asymmetric or f.delta_L != f.delta_U:
            what = (f"lower funnel {f.lower()}" if f.asymmetric else
                    f"delta_L {f.delta_L} != delta_U {f.delta_U}")
            _fail(f"controller.ppf{i}", what, "symmetric (no lower funnel, delta_L == delta_U)")
    if len({f.l for f in fs}) != 1:
        _fail("controller.ppf*.l", tuple(f.l for f in fs), "one rate shared by the three "
              "funnels")
    c = _slope(controller)
    s2 = theta if controller.u2_form == "eq16" else 1.0
    w = [f.delta_U * f.rho_inf for f in fs]
    return {"K1": controller.k1 * c / w[0], "K2": controller.k2 * c / (w[1] * s2),
            "K3": controller.k3 * c / (w[2] * theta), "w1": w[0], "w2": w[1], "w3": w[2],
            "r": min(f.rho0 / f.rho_inf for f in fs), "l": fs[0].l}
