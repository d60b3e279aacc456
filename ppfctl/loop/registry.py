"""The controller registry: everything ppfctl knows about a controller, in one spec.

A :class:`ControllerSpec` says which loop signals a controller measures,
which outputs and states it has, how its python-control block is built, what
the compiled engine runs for it, its parameters, the funnel signals a breach
detector watches, whether ``method="auto"`` should integrate it as stiff and
which verifications apply. :func:`ppfctl.closed_loop`, :func:`ppfctl.simulate`
(both engines, continuous and sampled), sweeps and the CLI read the spec, not
the controller's name.

The built-in controllers (``"passive"``, ``"proposed"``, ``"fac"``,
``"fac-ppf"``, and ``"held"``, a sampled-data controller's held command) are
registered below with :func:`register_controller`, as a user's controller
is; theirs name a kernel compiled into the engine (``kernel``), a user's are
plain functions compiled on first use (:mod:`ppfctl.loop.userkernels`).

``controller=`` of :func:`~ppfctl.closed_loop` and :func:`~ppfctl.simulate`
takes a registered name, a :class:`ControllerSpec`, a ``control.StateSpace``
whose inputs are measurement names (:func:`statespace_controller`), or a pair
``(K, measurements)`` of a static gain, ``u = -K m`` as :func:`control.lqr`
designs it (:func:`gain_controller`).
"""
from __future__ import annotations

import dataclasses
import inspect
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from ..blocks.signals import PLANT_STATES, REFERENCE_OUTPUTS
from ..params.model import ControllerParams
from ..params.scenario import Scenario
from .layout import KERNELS, SIGNAL_CODES

if TYPE_CHECKING:
    import control

__all__ = ["ControllerSpec", "MEASURABLE", "register_controller", "register_factory",
           "get_controller",
           "controller_names", "resolve_controller", "statespace_controller",
           "gain_controller", "load_controller"]

#: The loop signals a controller may measure, and the block that outputs each
#: (:func:`ppfctl.closed_loop` wires ``controller.<name>`` to it). The
#: accelerations are not measurable: they depend on the force (an algebraic loop).
MEASURABLE: dict[str, str] = ({s: "plant" for s in PLANT_STATES}
                              | {s: "reference" for s in REFERENCE_OUTPUTS}
                              | {"zr": "road", "zr_dot": "road", "w": "disturbance"})

_RESERVED = {f.name for f in dataclasses.fields(ControllerParams)}


def _bad(spec_name: Any, what: str) -> None:
    raise ValueError(f"controller {spec_name!r}: {what}")


def _positional_arity(fn: Callable) -> int | None:
    """Number of positional parameters of `fn` (None when it takes ``*args``)."""
    fn = getattr(fn, "py_func", fn)
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None
    kinds = [p.kind for p in sig.parameters.values()]
    if inspect.Parameter.VAR_POSITIONAL in kinds:
        return None
    return sum(k in (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
               for k in kinds)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller as the whole toolbox sees it.

    Parameters
    ----------
    name : str
        Registry name (``SimulationResult.controller``).
    outputs : tuple of str
        Output names; the first is the force ``"u"`` [N].
    measurements : tuple of str
        The loop signals it reads, in the order of its kernels' ``u``
        (names of :data:`MEASURABLE`).
    states : tuple of str or callable
        State names, or a function of the :class:`~ppfctl.params.scenario.Scenario`
        giving them (the FAC's rule weights depend on its number of sets).
    update, output : callable, optional
        A user's kernels ``update(t, x, u, params) -> dx`` and
        ``output(t, x, u, params) -> y`` (tuples or arrays; numba-compilable);
        ``update`` None for a static controller.
    parameters : mapping of str to float
        A user's named parameters and their defaults; the kernels' ``params``
        is their values in this order. They are keys ``controller.<name>`` of
        the loop's ``params`` and of ``overrides=`` / ``--set``.
    check : callable, optional
        ``check(parameters)`` raises ValueError naming a value that breaks a
        rule of the law (a negative damping); called whenever the spec is made,
        so also for each override, before anything runs.
    designed, design : tuple of str, callable, optional
        Kernel parameters computed from the scenario when the loop is built
        (a gain designed on the scenario's plant, its force limit):
        ``design(scenario, parameters)`` returns one float per name of
        `designed`. They follow the named parameters in the kernels' ``params``
        and are keys ``controller.<name>`` of the loop's ``params``, but not
        overrides (they follow from the parameters and the scenario).
    funnels : tuple of str
        Outputs that a breach detector watches. A user's are normalised
        errors relative to their wall (a breach is ``|value| >= 1``), checked
        by the compiled engine after every accepted step and at the output
        instants, and by ``engine="control"`` with a terminal event; the
        built-ins' are checked by their compiled funnel test.
    stiff : bool
        ``method="auto"`` integrates the loop with Radau IIA (else dopri5).
    verifications : tuple of str
        Checks of :mod:`ppfctl.analysis.verify` that apply (``"theorem1"``).
    kernel : {"user", "zero", "proposed", "fac", "held"}
        What the compiled engine runs: a user's kernels through C callbacks
        (:mod:`ppfctl.loop.userkernels`), or a kernel built into the engine
        (:data:`ppfctl.loop.layout.KERNELS`; the built-ins only).
    block_params, pack, block, sampled_law : callable, optional
        The built-ins' own hooks: the block's ``params`` for a scenario, the
        packed vector from the loop's ``params``, the python-control block,
        and the law a sampled run evaluates at each sample
        (``sampled_law(scenario, pc) -> (n_outputs, law, load)``). Derived
        from the kernels when not given.
    clips : bool
        ``controller.on_breach = "clip"`` applies (its kernel clips
        :math:`\\xi` inside the funnel).

    Raises
    ------
    ValueError
        A malformed spec: the message names the controller and the problem.

    Examples
    --------
    >>> from ppfctl.loop.registry import ControllerSpec
    >>> def sky(t, x, u, p):
    ...     return (-p[0] * u[0],)
    >>> spec = ControllerSpec("sky", ("u",), ("x2",), output=sky,
    ...                       parameters={"c_sky": 1500.0})
    >>> spec.loop_params(None)
    {'controller.c_sky': 1500.0}
    """

    name: str
    outputs: tuple
    measurements: tuple = ()
    states: Any = ()
    update: Callable | None = None
    output: Callable | None = None
    parameters: Mapping[str, float] = field(default_factory=dict)
    check: Callable | None = None
    designed: tuple = ()
    design: Callable | None = None
    funnels: tuple = ()
    stiff: bool = False
    verifications: tuple = ()
    kernel: str = "user"
    block_params: Callable | None = None
    pack: Callable | None = None
    block: Callable | None = None
    sampled_law: Callable | None = None
    clips: bool = False

    def __post_init__(self) -> None:
        n = self.name
        if not (isinstance(n, str) and n):
            _bad(n, "name must be a non-empty string")
        for attr in ("outputs", "measurements", "designed", "funnels", "verifications"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        if not callable(self.states):
            object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "parameters",
                           {str(k): float(v) for k, v in dict(self.parameters).items()})
        if not self.outputs or self.outputs[0] != "u":
            _bad(n, f"outputs = {self.outputs!r} is invalid: the first output must be 'u'")
        for m in self.measurements:
            if m not in MEASURABLE:
                _bad(n, f"measurement {m!r} is not a loop signal; measurable: "
                     + ", ".join(MEASURABLE))
        for f in self.funnels:
            if f not in self.outputs:
                _bad(n, f"funnel signal {f!r} is not one of its outputs {self.outputs!r}")
        if self.kernel not in KERNELS:
            _bad(n, f"kernel = {self.kernel!r} is invalid: must be one of "
                 + ", ".join(repr(k) for k in KERNELS))
        if bool(self.designed) != (self.design is not None):
            _bad(n, "designed and design go together: the names of the designed kernel "
                 "parameters and the function that computes them")
        if self.kernel == "user":
            self._check_user()
        if self.check is not None:
            self.check(self.parameters)

    def _check_user(self) -> None:
        n = self.name
        if self.output is None:
            _bad(n, "a user's controller needs an output kernel output(t, x, u, params)")
        for k in self.parameters:
            if not k.isidentifier() or k in _RESERVED:
                _bad(n, f"parameter name {k!r} is invalid: must be an identifier and not "
                     "a field of ControllerParams")
        for k in self.designed:
            if not k.isidentifier() or k in self.parameters:
                _bad(n, f"designed parameter name {k!r} is invalid: must be an identifier "
                     "and not a named parameter")
        states = self.states if isinstance(self.states, tuple) else ()
        if states and self.update is None:
            _bad(n, f"it has states {states!r} but no update kernel")
        x = np.zeros(len(states))
        u = np.zeros(len(self.measurements))
        # the parameters' defaults (the designed ones are not known yet): a
        # kernel that divides by a parameter is not failed for a zero one
        p = np.array([float(v) for v in self.parameters.values()]
                     + [0.0] * len(self.designed), dtype=float)
        for what, fn, size in (("output", self.output, len(self.outputs)),
                               ("update", self.update, len(states))):
            if fn is None:
                continue
            arity = _positional_arity(fn)
            if arity is not None and arity != 4:
                _bad(n, f"the {what} kernel takes {arity} arguments; must take "
                     "(t, x, u, params)")
            try:
                with np.errstate(all="ignore"):  # only the call and the size are checked
                    y = np.atleast_1d(np.asarray(getattr(fn, "py_func", fn)(0.0, x, u, p),
                                                 dtype=float))
            except Exception as exc:  # noqa: BLE001 - any failure is the kernel's
                _bad(n, f"the {what} kernel fails on zero inputs: {exc!r}")
            if y.size != size:
                _bad(n, f"the {what} kernel returns {y.size} values; must return {size} "
                     f"(its {'outputs' if what == 'output' else 'states'})")

    # ---- derived descriptions ------------------------------------------------
    def state_names(self, scenario: Scenario) -> tuple:
        """The controller's state names in `scenario`."""
        return tuple(self.states(scenario)) if callable(self.states) else self.states

    def loop_params(self, scenario: Scenario | None) -> dict:
        """The controller block's ``params`` (keys ``controller.*`` or ``fac.*``)."""
        if self.block_params is not None:
            return self.block_params(scenario)
        out = {f"controller.{k}": v for k, v in self.parameters.items()}
        if self.design is not None:
            if scenario is None:
                _bad(self.name, "its kernel parameters are designed from a scenario: "
                     "scenario = None is invalid")
            values = [float(v) for v in self.design(scenario, dict(self.parameters))]
            if len(values) != len(self.designed):
                _bad(self.name, f"design returned {len(values)} values; must return "
                     f"{len(self.designed)} (designed = {self.designed!r})")
            out |= {f"controller.{k}": v for k, v in zip(self.designed, values)}
        return out

    def kernel_params(self, params: Mapping) -> np.ndarray:
        """A user's kernels' ``params`` vector from the loop's ``params``."""
        return np.array([float(params[f"controller.{k}"])
                         for k in (*self.parameters, *self.designed)], dtype=float)

    def packed(self, scenario: Scenario, params: Mapping) -> np.ndarray:
        """The compiled engine's packed controller vector from the loop's ``params``."""
        if self.pack is not None:
            return self.pack(params)
        if self.kernel != "user":
            return np.zeros(1)
        from .userkernels import pack_user

        return pack_user([SIGNAL_CODES[m] for m in self.measurements],
                         len(self.state_names(scenario)), len(self.outputs),
                         len(PLANT_STATES) + len(REFERENCE_OUTPUTS),
                         self.kernel_params(params),
                         [self.outputs.index(f) for f in self.funnels])

    def callbacks(self) -> tuple[tuple | None, float]:
        """The compiled ``(update, output)`` callbacks of a user's kernels (None
        for a built-in) and the seconds compiling them took now.

        With funnel signals the output callback is repeated,
        ``(update, output, output)``: the engine compiles its funnel test
        after each step for that type only
        (:func:`ppfctl.engine.rhs.step_funnel_ratio`)."""
        if self.kernel != "user":
            return None, 0.0
        from .userkernels import compile_kernels

        cbs, seconds = compile_kernels(self.update, self.output)
        return (cbs + (cbs[1],) if self.funnels else cbs), seconds

    def make_block(self, scenario: Scenario) -> control.NonlinearIOSystem:
        """The python-control block named ``controller``."""
        import control

        from ..blocks.nlsys import make_block

        if self.block is not None:
            return self.block(scenario)
        if self.kernel != "user":
            return control.NonlinearIOSystem(None, lambda t, x, u, p: np.zeros(1),
                                             inputs=0, outputs=self.outputs,
                                             name="controller")
        return make_block(self.update, self.output, self.kernel_params,
                          name="controller", inputs=self.measurements,
                          outputs=self.outputs, states=self.state_names(scenario) or None,
                          params=self.loop_params(scenario))

    def with_parameters(self, values: Mapping[str, Any]) -> "ControllerSpec":
        """A copy with some ``parameters`` replaced (keys with or without
        the ``controller.`` prefix)."""
        new = dict(self.parameters)
        for key, v in values.items():
            k = key[len("controller."):] if key.startswith("controller.") else key
            if k not in new:
                _bad(self.name, f"unknown parameter {key!r}; its parameters: "
                     + ", ".join(f"controller.{p}" for p in new))
            new[k] = float(v)
        return dataclasses.replace(self, parameters=new)

    def split_overrides(self, overrides: Mapping[str, Any] | None
                        ) -> tuple["ControllerSpec", dict]:
        """This spec with its own parameters from `overrides`, and the other overrides."""
        mine = {k: v for k, v in (overrides or {}).items()
                if k.startswith("controller.") and k[len("controller."):] in self.parameters}
        rest = {k: v for k, v in (overrides or {}).items() if k not in mine}
        return (self.with_parameters(mine) if mine else self), rest


#: name -> spec, or the factory that builds it on its first look-up
#: (:func:`register_factory`)
_REGISTRY: dict[str, ControllerSpec | Callable[[], ControllerSpec]] = {}


def register_controller(spec: ControllerSpec, replace: bool = False) -> ControllerSpec:
    """Add `spec` to the registry under ``spec.name``; returns it.

    Raises
    ------
    ValueError
        The name is taken (unless `replace`).

    Examples
    --------
    >>> from ppfctl.loop.registry import ControllerSpec, register_controller, get_controller
    >>> spec = register_controller(ControllerSpec(
    ...     "doc-zero", ("u",), output=lambda t, x, u, p: (0.0,)), replace=True)
    >>> get_controller("doc-zero") is spec
    True
    """
    if not isinstance(spec, ControllerSpec):
        raise ValueError(f"spec = {spec!r} is invalid: must be a ControllerSpec")
    if spec.name in _REGISTRY and not replace:
        raise ValueError(f"controller {spec.name!r} is already registered (replace=True "
                         "to replace it)")
    _REGISTRY[spec.name] = spec
    return spec


def register_factory(name: str, factory: Callable[[], ControllerSpec]) -> None:
    """Register `name` now and build its spec with ``factory()`` on its first look-up.

    For a controller whose spec is costly to build (its kernels compile with
    numba, its defaults need a design): listing the controllers, as the
    command line's help does, builds nothing.

    Raises
    ------
    ValueError
        The name is taken, or `factory` is not callable.

    Examples
    --------
    >>> from ppfctl.loop.registry import ControllerSpec, register_factory, get_controller
    >>> register_factory("doc-late", lambda: ControllerSpec(
    ...     "doc-late", ("u",), output=lambda t, x, u, p: (0.0,)))
    >>> get_controller("doc-late").name
    'doc-late'
    """
    if not callable(factory):
        raise ValueError(f"factory = {factory!r} is invalid: must be callable")
    if name in _REGISTRY:
        raise ValueError(f"controller {name!r} is already registered")
    _REGISTRY[name] = factory


def controller_names(include_internal: bool = False) -> tuple:
    """Names of the registered controllers (without ``"held"``, a sampled run's own)."""
    return tuple(n for n in _REGISTRY if include_internal or n != "held")


def get_controller(name: str) -> ControllerSpec:
    """The registered spec of `name`; ValueError naming the registered ones."""
    try:
        spec = _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"controller = {name!r} is invalid: must be one of "
                         + ", ".join(repr(c) for c in controller_names())
                         + ", a ControllerSpec, a control.StateSpace or (K, measurements)"
                         ) from None
    if not isinstance(spec, ControllerSpec):
        spec = _REGISTRY[name] = spec()
    return spec


def statespace_controller(sys: control.StateSpace, measurements: Sequence[str] | None = None,
                          name: str = "statespace") -> ControllerSpec:
    """A linear controller ``dx = A x + B m, [u, ...] = C x + D m`` on named measurements.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous time; its inputs are the measurements, its first output the force.
    measurements : sequence of str, optional
        Names of its inputs (default: ``sys.input_labels``); one per input.
    name : str
        Registry name of the spec.

    Returns
    -------
    ControllerSpec
        Parameters ``A_i_j``, ``B_i_j``, ``C_i_j``, ``D_i_j`` (``controller.A_0_0``, ...),
        and the designed ``u_max``: the force, its first output, is limited to
        ``controller.u_max`` as every built-in's and baseline's is (the other
        outputs and the states are not told).

    Examples
    --------
    >>> import control
    >>> from ppfctl.loop.registry import statespace_controller
    >>> k = control.ss([], [], [], [[-1500.0]], inputs=["x2"], outputs=["u"])
    >>> statespace_controller(k).parameters
    {'D_0_0': -1500.0}
    """
    import control

    if not isinstance(sys, control.StateSpace):
        raise ValueError(f"sys = {sys!r} is invalid: must be a control.StateSpace")
    if not control.isctime(sys, strict=False):
        _bad(name, f"the StateSpace has dt = {sys.dt!r}; must be continuous time")
    meas = tuple(sys.input_labels if measurements is None else measurements)
    if len(meas) != sys.ninputs:
        _bad(name, f"the StateSpace has {sys.ninputs} inputs but {len(meas)} measurement "
             f"names {meas!r}")
    outs = list(sys.output_labels)
    if sys.noutputs == 1 or "u" not in outs:
        outs[0] = "u"
    params = {}
    for mat, M in (("A", sys.A), ("B", sys.B), ("C", sys.C), ("D", sys.D)):
        for (i, j), v in np.ndenumerate(np.asarray(M, dtype=float)):
            params[f"{mat}_{i}_{j}"] = v
    from ..blocks.controllers.baselines import limit_only
    from .userkernels import linear_output, linear_update

    return ControllerSpec(name, tuple(outs), meas,
                          states=tuple(f"xc{k}" for k in range(sys.nstates)),
                          update=linear_update if sys.nstates else None,
                          output=linear_output, parameters=params,
                          designed=("u_max",), design=limit_only)


def gain_controller(K, measurements: Sequence[str], name: str = "gain") -> ControllerSpec:
    """The static feedback ``u = -K m`` (:func:`control.lqr`'s sign) on named measurements.

    Examples
    --------
    >>> from ppfctl.loop.registry import gain_controller
    >>> gain_controller([[1500.0, 0.0]], ("x2", "x4")).parameters
    {'D_0_0': -1500.0, 'D_0_1': -0.0}
    """
    import control

    K = np.atleast_2d(np.asarray(K, dtype=float))
    meas = tuple(measurements)
    if K.shape != (1, len(meas)):
        _bad(name, f"the gain has shape {K.shape}; must be (1, {len(meas)}) for the "
             f"measurements {meas!r}")
    return statespace_controller(control.ss([], [], [], -K, inputs=list(meas),
                                            outputs=["u"]), meas, name)


def resolve_controller(controller: Any) -> ControllerSpec:
    """The :class:`ControllerSpec` of a ``controller=`` argument (see the module)."""
    if isinstance(controller, ControllerSpec):
        return controller
    if isinstance(controller, str):
        return get_controller(controller)
    import control

    if isinstance(controller, control.StateSpace):
        return statespace_controller(controller)
    if isinstance(controller, tuple) and len(controller) == 2:
        return gain_controller(*controller)
    return get_controller(controller)


def load_controller(ref: str) -> ControllerSpec:
    """A spec from ``"module:attr"`` (the CLI's ``--controller``), or a registered name.

    The attribute may be a :class:`ControllerSpec`, a ``control.StateSpace``
    or a ``(K, measurements)`` pair.
    """
    if ":" not in ref:
        return get_controller(ref)
    import importlib

    mod, _, attr = ref.partition(":")
    try:
        obj = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"controller = {ref!r} is invalid: cannot load it ({exc})") from None
    return resolve_controller(obj)

