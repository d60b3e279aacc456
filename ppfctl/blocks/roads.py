"""Road excitations (eq. 56, eq. 58, Sec. 4.3, measured files) and the Table 5 disturbance.

Each road is a :class:`control.NonlinearIOSystem` with outputs ``zr`` and
``zr_dot``:

* the random road of eq. (56) is a first-order filter (state ``zr``) driven by
  a held noise source (block ``noise``, output ``omega``): the samples are held
  for ``hold_time`` exactly, not interpolated;
* bump, sine and file roads are static functions of time.

The disturbance block gives the sprung-mass acceleration ``w`` of Table 5.

Every block's ``params`` are named keys, one :class:`~ppfctl.blocks.packing.PackedLayout`
per block (:data:`ROAD_LAYOUTS`, :data:`NOISE`, :data:`DISTURBANCE`): the
random road's ``road.cutoff`` and ``road.gain`` (:math:`2\\pi n_z V` and
:math:`2\\pi n_0\\sqrt{G_z(n_0) V}` of eq. 56), the bump's ``road.amplitude``
(:math:`\\alpha/4`), ``road.speed`` [m/s] and ``road.length``, the sine's
``road.amplitude`` and ``road.frequency``, a file road's ``road.t``,
``road.zr``, ``road.zr_dot``; the noise's ``noise.hold_time`` and
``noise.omega`` (the samples); the disturbance's ``disturbance.gain`` (0 off,
1 an acceleration, :math:`1/m_s` a force) and ``a1, f1, a2, f2``. A
python-control user overrides them by key, e.g.
``control.input_output_response(sys, T, 0, X0, params={"road.amplitude": 0.05})``;
the compiled engine packs its vectors with the same layouts.
"""
from __future__ import annotations

import csv
import math
import os
from typing import Mapping

import control
import numpy as np

from ..jit import jit
from .nlsys import make_block
from .packing import PackedLayout
from ..params.roads import KMH, BumpRoad, Disturbance, FileRoad, RandomRoad, SineRoad
from .signals import ROAD_KINDS, ROAD_OUTPUTS

__all__ = ["road_acceleration", "road_acceleration_output", "road_acceleration_block",
           "ISO8608_CLASSES", "iso8608_roughness", "iso8608_road", "road_noise",
           "read_road_csv", "road_blocks", "road_params", "disturbance_block",
           "disturbance_params", "random_road_update", "random_road_output",
           "held_noise_output", "bump_road_output", "sine_road_output", "table_road_output",
           "disturbance_output", "road_profile", "random_road_rate", "bump_road", "sine_road",
           "table_road", "disturbance", "RANDOM_ROAD", "BUMP_ROAD", "SINE_ROAD", "FILE_ROAD",
           "ROAD_LAYOUTS", "NOISE", "DISTURBANCE", "ROAD_ACCELERATION", "pack_road",
           "pack_noise", "pack_disturbance", "pack_road_acceleration"]

#: Eq. (56)'s filter :math:`\\dot z_r = -a z_r + b\\,\\omega`: ``cutoff`` a [1/s], ``gain`` b.
RANDOM_ROAD = PackedLayout(("cutoff", "gain"))
#: Eq. (58): ``amplitude`` :math:`\\alpha/4` [m], ``speed`` V [m/s], ``length`` l [m].
BUMP_ROAD = PackedLayout(("amplitude", "speed", "length"))
#: Sec. 4.3: ``amplitude`` A [m], ``frequency`` f [Hz].
SINE_ROAD = PackedLayout(("amplitude", "frequency"))
#: A measured profile: the samples ``t`` [s], ``zr`` [m], ``zr_dot`` [m/s], of one length.
FILE_ROAD = PackedLayout(("t", "zr", "zr_dot"), widths={"t": None, "zr": None, "zr_dot": None})
#: Each road kind's layout (keys ``road.<key>``).
ROAD_LAYOUTS = {"random": RANDOM_ROAD, "bump": BUMP_ROAD, "sine": SINE_ROAD, "file": FILE_ROAD}
#: The held noise of eq. (56): ``hold_time`` h [s] and the samples ``omega`` (keys ``noise.<key>``).
NOISE = PackedLayout(("hold_time", "omega"), widths={"omega": None})
#: Table 5: ``gain`` (0: off, 1: an acceleration, 1/m_s: a force [N]),
#: ``a1, f1, a2, f2`` (keys ``disturbance.<key>``).
DISTURBANCE = PackedLayout(("gain", "a1", "f1", "a2", "f2"))
#: The road-acceleration block: ``kind`` (a road kind), then the road's own
#: vector, packed from the road's keys ``road.<key>``.
ROAD_ACCELERATION = PackedLayout(("kind",))

_CUTOFF, _GAIN = RANDOM_ROAD.offset("cutoff"), RANDOM_ROAD.offset("gain")
_B_AMP, _B_SPEED, _B_LENGTH = (BUMP_ROAD.offset(k) for k in ("amplitude", "speed", "length"))
_S_AMP, _S_FREQ = SINE_ROAD.offset("amplitude"), SINE_ROAD.offset("frequency")
_HOLD, _OMEGA = NOISE.offset("hold_time"), NOISE.offset("omega")
_D_GAIN, _D_A1, _D_F1, _D_A2, _D_F2 = (DISTURBANCE.offset(k) for k in DISTURBANCE.keys)
_N_FILE = len(FILE_ROAD.keys)
_KIND, _ROAD_AT = ROAD_ACCELERATION.offset("kind"), ROAD_ACCELERATION.size


#: ISO 8608 class means of the displacement PSD G_d(n0) at n0 = 0.1 cycle/m [m^3].
ISO8608_CLASSES = {c: 16e-6 * 4.0 ** i for i, c in enumerate("ABCDEFGH")}


def iso8608_roughness(road_class: str) -> float:
    """Geometric-mean roughness :math:`G_d(n_0)` of an ISO 8608 class A-H [m^3].

    Examples
    --------
    >>> from ppfctl.blocks.roads import iso8608_roughness
    >>> iso8608_roughness("C")          # the paper's G_z(n0) = 256e-6
    0.000256
    """
    key = str(road_class).upper()
    if key not in ISO8608_CLASSES:
        raise ValueError(f"road_class = {road_class!r} is invalid: must be one of "
                         + ", ".join(ISO8608_CLASSES))
    return ISO8608_CLASSES[key]


def iso8608_road(road_class: str, speed_kmh: float, **fields) -> RandomRoad:
    """A :class:`~ppfctl.params.roads.RandomRoad` with the roughness of an ISO 8608 class."""
    return RandomRoad(speed_kmh=speed_kmh, G_z_n0=iso8608_roughness(road_class),
                      **fields)


def road_noise(road: RandomRoad, duration: float) -> np.ndarray:
    """The held noise samples :math:`\\omega_k` of eq. (56) for `duration` seconds.

    Sample k holds on :math:`[k h, (k+1) h)` with h = ``road.hold_time``. The
    sequence depends on the seed only (a longer duration extends it), so every
    speed sees the same noise, as the paper's tables did.
    """
    n = int(math.ceil(duration / road.hold_time - 1e-9)) + 1
    omega = np.random.default_rng(road.seed).standard_normal(n)
    if road.noise == "white":
        omega /= math.sqrt(road.hold_time)
    return omega


def read_road_csv(path: str | os.PathLike, speed_kmh: float | None = None
                  ) -> FileRoad:
    """Read a measured road profile.

    Parameters
    ----------
    path : path-like
        CSV with a header row: ``t,zr`` or ``t,zr,zr_dot`` (time [s], height
        [m], rate [m/s]), or ``x,zr`` (distance [m]) together with `speed_kmh`.
    speed_kmh : float, optional
        Required for a distance profile; converts x to t = x / V.

    Returns
    -------
    FileRoad

    Raises
    ------
    ValueError
        Missing columns, fewer than two rows, non-numeric or non-finite cells,
        or a time/distance column that is not strictly increasing; the message
        names the file, the column and the row.
    """
    path = os.fspath(path)
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise ValueError(f"road file {path!r} cannot be read: {exc.strerror}") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"road file {path!r} is empty: must have a header "
                         "'t,zr[,zr_dot]' or 'x,zr' and >= 2 rows")
    header = [c.strip().lower() for c in rows[0]]
    if "zr" not in header or not ({"t", "x"} & set(header)):
        raise ValueError(f"road file {path!r} header {rows[0]} is invalid: must "
                         "name columns 't,zr[,zr_dot]' or 'x,zr'")
    data = {}
    for j, name in enumerate(header):
        col = []
        for i, r in enumerate(rows[1:], start=2):
            try:
                col.append(float(r[j]))
            except (IndexError, ValueError):
                cell = r[j] if j < len(r) else "<missing>"
                raise ValueError(f"road file {path!r} line {i} column {name!r} = "
                                 f"{cell!r} is invalid: must be a number") from None
        data[name] = np.array(col)
    if "t" in data:
        t = data["t"]
        source_speed = 0.0 if speed_kmh is None else float(speed_kmh)
    else:
        if speed_kmh is None or not speed_kmh > 0:
            raise ValueError(f"road file {path!r} gives distance x: speed_kmh = "
                             f"{speed_kmh!r} is invalid: must be > 0")
        t = data["x"] / (speed_kmh * KMH)
        source_speed = float(speed_kmh)
    try:
        return FileRoad(t=t, zr=data["zr"], zr_dot=data.get("zr_dot"),
                        speed_kmh=source_speed, source=path)
    except ValueError as exc:
        raise ValueError(f"road file {path!r}: {exc}") from None


# --------------------------------------------------------------------------
# Block functions (plain, compiled by numba when available)
# --------------------------------------------------------------------------
@jit
def random_road_rate(zr, omega, p):
    """Eq. (56): :math:`\\dot z_r = -a z_r + b\\,\\omega`; `p` as :data:`RANDOM_ROAD`."""
    return -p[_CUTOFF] * zr + p[_GAIN] * omega


@jit
def random_road_update(t, x, u, p):
    """State derivative of the random road; ``u = [omega]``."""
    dx = np.empty(1)
    dx[0] = random_road_rate(x[0], u[0], p)
    return dx


@jit
def random_road_output(t, x, u, p):
    """``[zr, zr_dot]`` of the random road."""
    y = np.empty(2)
    y[0] = x[0]
    y[1] = random_road_rate(x[0], u[0], p)
    return y


@jit
def held_noise_output(t, x, u, p):
    """Sample-and-hold noise; `p` as :data:`NOISE`, ``[hold_time, omega_0, omega_1, ...]``."""
    n = p.size - _OMEGA
    k = int(math.floor(t / p[_HOLD] + 1e-9))  # round-off at the hold instants
    k = min(max(k, 0), n - 1)
    y = np.empty(1)
    y[0] = p[_OMEGA + k]
    return y


@jit
def bump_road(t, p):
    """Eq. (58) ``(zr, zr_dot)``; `p` as :data:`BUMP_ROAD`."""
    amp, v, length = p[_B_AMP], p[_B_SPEED], p[_B_LENGTH]  # read before the branch (see ppfctl.jit)
    w = 2.0 * math.pi * v / length
    if 0.0 <= t <= length / v:
        return amp * (1.0 - math.cos(w * t)), amp * w * math.sin(w * t)
    return 0.0, 0.0


@jit
def sine_road(t, p):
    """Sec. 4.3 ``(zr, zr_dot)`` of :math:`z_r = A\\sin 2\\pi f t`; `p` as :data:`SINE_ROAD`."""
    w = 2.0 * math.pi * p[_S_FREQ]
    return p[_S_AMP] * math.sin(w * t), p[_S_AMP] * w * math.cos(w * t)


@jit
def road_acceleration(t, zr_dot, kind, p):
    """Road acceleration :math:`\\ddot z_r` for the reading ``reference.base="road"``.

    ``kind`` as :data:`~ppfctl.blocks.signals.ROAD_KINDS` (0 random, 1 bump, 2 sine);
    `p` the road's packed parameters (:data:`ROAD_LAYOUTS`). On the random road it is
    :math:`-a\\dot z_r`, the derivative of eq. (56) between the hold instants
    (the jumps of the held noise are impulses, which no reading of eq. (8) can
    feed to a mass; they are left out).
    """
    if kind == 0:
        return -p[_CUTOFF] * zr_dot
    # read before the branch (see ppfctl.jit): a bump's amplitude and speed sit
    # where a sine's amplitude and frequency do (tests/test_roads.py checks)
    amp, p1 = p[_B_AMP], p[_B_SPEED]
    if kind == 1:
        length = p[_B_LENGTH]
        w = 2.0 * math.pi * p1 / length
        return amp * w * w * math.cos(w * t) if 0.0 <= t <= length / p1 else 0.0
    w = 2.0 * math.pi * p1
    return -amp * w * w * math.sin(w * t)


@jit
def road_acceleration_output(t, x, u, p):
    """``[zr_ddot]`` from ``u = [zr_dot]``; ``p = [kind, road parameters...]`` (:func:`pack_road_acceleration`)."""
    y = np.empty(1)
    y[0] = road_acceleration(t, u[0], int(p[_KIND]), p[_ROAD_AT:])
    return y


@jit
def table_road(t, p):
    """Measured profile ``(zr, zr_dot)``, linear interpolation; `p` as :data:`FILE_ROAD`,
    ``[t_0.., zr_0.., zr_dot_0..]``."""
    n = p.size // _N_FILE
    ts = p[0:n]
    return (np.interp(t, ts, p[n:2 * n]),
            np.interp(t, ts, p[2 * n:3 * n]))


@jit
def disturbance(t, p):
    """Table 5: :math:`w = g(a_1\\sin 2\\pi f_1 t + a_2\\sin 2\\pi f_2 t)`; `p` as :data:`DISTURBANCE`."""
    if p[_D_GAIN] == 0.0:
        return 0.0
    return p[_D_GAIN] * (p[_D_A1] * math.sin(2.0 * math.pi * p[_D_F1] * t)
                         + p[_D_A2] * math.sin(2.0 * math.pi * p[_D_F2] * t))


@jit
def _pair(a, b):
    y = np.empty(2)
    y[0] = a
    y[1] = b
    return y


@jit
def bump_road_output(t, x, u, p):
    """Block output ``[zr, zr_dot]`` of :func:`bump_road`."""
    zr, zd = bump_road(t, p)
    return _pair(zr, zd)


@jit
def sine_road_output(t, x, u, p):
    """Block output ``[zr, zr_dot]`` of :func:`sine_road`."""
    zr, zd = sine_road(t, p)
    return _pair(zr, zd)


@jit
def table_road_output(t, x, u, p):
    """Block output ``[zr, zr_dot]`` of :func:`table_road`."""
    zr, zd = table_road(t, p)
    return _pair(zr, zd)


@jit
def disturbance_output(t, x, u, p):
    """Block output ``[w]`` of :func:`disturbance`."""
    y = np.empty(1)
    y[0] = disturbance(t, p)
    return y


# --------------------------------------------------------------------------
# Parameters and blocks
# --------------------------------------------------------------------------
def road_params(road, duration: float) -> dict:
    """Block parameters of a road: its keys ``road.<key>`` (:data:`ROAD_LAYOUTS`)
    and, for eq. (56), the noise's ``noise.hold_time`` and ``noise.omega`` (:data:`NOISE`).

    Examples
    --------
    >>> from ppfctl.blocks.roads import road_params
    >>> from ppfctl.params.roads import SineRoad
    >>> road_params(SineRoad(amplitude=0.02, frequency=1.5), 10.0)
    {'road.amplitude': 0.02, 'road.frequency': 1.5}
    """
    if isinstance(road, RandomRoad):
        v = road.speed
        values = {"cutoff": 2.0 * math.pi * road.n_z * v,
                  "gain": 2.0 * math.pi * road.n0 * math.sqrt(road.G_z_n0 * v)}
        noise = {"hold_time": road.hold_time, "omega": road_noise(road, duration)}
        return RANDOM_ROAD.keyed("road", values) | NOISE.keyed("noise", noise)
    if isinstance(road, BumpRoad):
        values = {"amplitude": road.height / road.amplitude_divisor, "speed": road.speed,
                  "length": road.length}
    elif isinstance(road, SineRoad):
        values = {"amplitude": road.amplitude, "frequency": road.frequency}
    elif isinstance(road, FileRoad):
        values = {"t": road.t, "zr": road.zr, "zr_dot": road.zr_dot}
    else:
        raise TypeError(f"road = {road!r} is invalid: must be a RandomRoad, BumpRoad, "
                        "SineRoad or FileRoad")
    return ROAD_LAYOUTS[road.kind].keyed("road", values)


def pack_road(params: Mapping, kind: str, prefix: str = "road") -> np.ndarray:
    """The packed vector of a road of `kind` (:data:`ROAD_LAYOUTS`) from its keys."""
    return ROAD_LAYOUTS[kind].pack(params, prefix)


def pack_noise(params: Mapping, prefix: str = "noise") -> np.ndarray:
    """The packed vector of the held noise (:data:`NOISE`) from its keys."""
    return NOISE.pack(params, prefix)


def pack_disturbance(params: Mapping, prefix: str = "disturbance") -> np.ndarray:
    """The packed vector of the disturbance (:data:`DISTURBANCE`) from its keys."""
    return DISTURBANCE.pack(params, prefix)


def pack_road_acceleration(params: Mapping, prefix: str = "road_acc",
                           road: str = "road") -> np.ndarray:
    """``[kind, road...]`` of :func:`road_acceleration_output`: the code of
    ``road_acc.kind`` and the road's vector, from the road's own keys (one key
    changes both blocks)."""
    kind = params[f"{prefix}.kind"]
    return np.concatenate((ROAD_ACCELERATION.pack(params, prefix,
                                                  codes={"kind": ROAD_KINDS.__getitem__}),
                           pack_road(params, kind, road)))


_ROAD_OUTPUT_FUNCS = {"bump": bump_road_output, "sine": sine_road_output,
                      "file": table_road_output}


def road_acceleration_block(road, duration: float) -> control.NonlinearIOSystem:
    """Static block ``road_acc``: input ``zr_dot``, output ``zr_ddot`` (:func:`road_acceleration`).

    For a random, bump or sine road (:class:`~ppfctl.params.scenario.Scenario` rejects
    the reading with a file road). Its ``params`` are ``road_acc.kind`` and the
    road's keys (:func:`road_params`), which the road block carries as well.
    """
    if road.kind == "file":
        raise ValueError("road.kind = 'file' is invalid for the road acceleration: "
                         "must be 'random', 'bump' or 'sine'")
    params = {k: v for k, v in road_params(road, duration).items() if k.startswith("road.")}
    return make_block(None, road_acceleration_output, pack_road_acceleration,
                      name="road_acc", inputs=("zr_dot",), outputs=("zr_ddot",),
                      params={"road_acc.kind": road.kind} | params)


def road_blocks(road, duration: float) -> list:
    """The road as python-control blocks with outputs ``zr, zr_dot``.

    Parameters
    ----------
    road : RandomRoad, BumpRoad, SineRoad or FileRoad
        The road.
    duration : float
        Horizon [s]; sizes the noise sequence of a random road.

    Returns
    -------
    list of control.NonlinearIOSystem
        ``[road, noise]`` for eq. (56) (the filter with state ``zr`` and input
        ``omega``, and the held noise source), ``[road]`` otherwise; their
        ``params`` are :func:`road_params`' keys.
    """
    params = road_params(road, duration)
    own = {k: v for k, v in params.items() if k.startswith("road.")}
    pack = lambda prm: pack_road(prm, road.kind)  # noqa: E731
    if isinstance(road, RandomRoad):
        filt = make_block(random_road_update, random_road_output, pack, name="road",
                          inputs=("omega",), outputs=ROAD_OUTPUTS, states=("zr",),
                          params=own)
        noise = make_block(None, held_noise_output, pack_noise, name="noise", inputs=0,
                           outputs=("omega",),
                           params={k: v for k, v in params.items() if k.startswith("noise.")})
        return [filt, noise]
    return [make_block(None, _ROAD_OUTPUT_FUNCS[road.kind], pack, name="road", inputs=0,
                       outputs=ROAD_OUTPUTS, params=own)]


def disturbance_params(dist: Disturbance, m_s: float) -> dict:
    """Block parameters of the disturbance (:data:`DISTURBANCE`); a force is
    turned into ``w = F / m_s`` by its ``gain``."""
    gain = 0.0 if not dist.enabled else (1.0 if dist.kind == "acceleration" else 1.0 / m_s)
    return DISTURBANCE.keyed("disturbance", {"gain": gain, "a1": dist.a1, "f1": dist.f1,
                                             "a2": dist.a2, "f2": dist.f2})


def disturbance_block(dist: Disturbance | None = None, m_s: float = 240.0
                      ) -> control.NonlinearIOSystem:
    """Table 5's disturbance as a static block with output ``w`` [m/s^2]."""
    dist = Disturbance(enabled=True) if dist is None else dist
    return make_block(None, disturbance_output, pack_disturbance, name="disturbance",
                      inputs=0, outputs=("w",), params=disturbance_params(dist, m_s))


def road_profile(road, t: np.ndarray, duration: float | None = None) -> np.ndarray:
    """Evaluate ``zr`` and ``zr_dot`` on a time grid, shape ``(2, len(t))``.

    For the random road this integrates eq. (56) exactly over each hold
    interval (the filter is linear), so it is a reference for the engines.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0 or np.any(~np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("t is invalid: must be a non-empty, finite, sorted 1-D array")
    if t[0] < 0:
        raise ValueError(f"t[0] = {t[0]} is invalid: must be >= 0")
    duration = float(t[-1]) if duration is None else duration
    p = road_params(road, max(duration, float(t[-1])))
    out = np.empty((2, t.size))
    if isinstance(road, RandomRoad):
        a, b = p["road.cutoff"], p["road.gain"]
        hold = p["noise.hold_time"]
        omega = p["noise.omega"]
        # sample k holds on [k h, (k+1) h); the 1e-9 absorbs round-off in t / h
        k = np.minimum(np.floor(t / hold + 1e-9).astype(int), omega.size - 1)
        # exact solution of the linear filter: state at each hold boundary first
        edges = np.arange(omega.size + 1) * hold
        decay = math.exp(-a * hold)
        gain = (1 - decay) / a if a > 0 else hold
        z_edge = np.zeros(omega.size + 1)
        for i in range(omega.size):
            z_edge[i + 1] = z_edge[i] * decay + b * omega[i] * gain
        tau = t - edges[k]
        dk = np.exp(-a * tau)
        gk = (1 - dk) / a if a > 0 else tau
        out[0] = z_edge[k] * dk + b * omega[k] * gk
        out[1] = -a * out[0] + b * omega[k]
        return out
    func = _ROAD_OUTPUT_FUNCS[road.kind]
    rp = pack_road(p, road.kind)
    for i, ti in enumerate(t):
        out[:, i] = func(float(ti), np.zeros(0), np.zeros(0), rp)
    return out
