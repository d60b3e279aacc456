"""The roads and the sprung-mass disturbance of the paper's scenarios.

* :class:`RandomRoad`, :class:`BumpRoad`, :class:`SineRoad` -- eq. (56), (58)
  and Sec. 4.3;
* :class:`FileRoad` -- a measured road profile;
* :class:`Disturbance` -- Table 5.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import _choice, _fail, _finite, _nonnegative, _positive

__all__ = ["RandomRoad", "BumpRoad", "SineRoad", "FileRoad", "Disturbance", "KMH"]


#: One km/h in m/s (eq. 56 uses V in m/s, :doc:`reading 2 </readings>`).
KMH = 1.0 / 3.6


# --------------------------------------------------------------------------
# Roads and the disturbance
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class RandomRoad:
    """Filtered white-noise road of eq. (56).

    :math:`\\dot z_r = -2\\pi n_z V z_r + 2\\pi n_0\\sqrt{G_z(n_0) V}\\,\\omega(t)`
    with V in m/s.

    Parameters
    ----------
    speed_kmh : float
        Vehicle speed [km/h].
    n_z, n0, G_z_n0 : float
        Cut-off and reference spatial frequencies [1/m] and the road roughness
        :math:`G_z(n_0)` [m^3] of eq. (56).
    hold_time : float
        Each sample of :math:`\\omega` is held this long [s]; the paper's
        numbers follow unit-variance samples held 0.01 s (:doc:`reading 2 </readings>`).
    noise : {"held", "white"}
        ``"held"``: unit-variance samples (the paper's MATLAB ``randn``
        convention); ``"white"``: samples of variance ``1/hold_time``, the
        discretisation of unit-PSD white noise.
    seed : int
        Seed of the noise sequence; the same seed gives the same road at every
        speed (as the paper's tables evidently did).
    """

    speed_kmh: float = 100.0
    n_z: float = 1e-4
    n0: float = 0.1
    G_z_n0: float = 256e-6
    hold_time: float = 0.01
    noise: str = "held"
    seed: int = 0

    kind = "random"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "speed_kmh", "n0", "G_z_n0", "hold_time")
        _nonnegative(o, self, "n_z")
        _choice(o, self, "noise", ("held", "white"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            _fail(o, "seed", self.seed, "an integer >= 0")

    @property
    def speed(self) -> float:
        """Speed in m/s."""
        return self.speed_kmh * KMH


@dataclass(frozen=True)
class BumpRoad:
    """Single bump of eq. (58).

    :math:`z_r = \\frac{\\alpha}{4}(1 - \\cos(2\\pi V t / l))` for
    :math:`0 \\le t \\le l/V`, zero after. ``amplitude_divisor`` is the 4 of
    eq. (58) as printed (many papers use 2, which makes ``height`` the peak).
    """

    speed_kmh: float = 40.0
    height: float = 0.1
    length: float = 5.0
    amplitude_divisor: float = 4.0

    kind = "bump"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "speed_kmh", "length", "amplitude_divisor")

    @property
    def speed(self) -> float:
        """Speed in m/s."""
        return self.speed_kmh * KMH


@dataclass(frozen=True)
class SineRoad:
    """Sinusoidal road of Sec. 4.3, :math:`z_r = A\\sin(2\\pi f t)`."""

    amplitude: float = 0.025
    frequency: float = 1.0
    speed_kmh: float = 40.0

    kind = "sine"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "frequency", "speed_kmh")


@dataclass(frozen=True, eq=False)
class FileRoad:
    """A measured road profile in time, :math:`z_r(t)` and :math:`\\dot z_r(t)`.

    Build it with :func:`ppfctl.blocks.roads.read_road_csv` or from arrays. Between
    samples the profile is interpolated linearly; ``zr_dot`` defaults to the
    finite-difference gradient of ``zr``. Beyond the last sample the road holds
    its last value.
    """

    t: np.ndarray
    zr: np.ndarray
    zr_dot: np.ndarray | None = None
    speed_kmh: float = 0.0
    source: str = "<arrays>"

    kind = "file"

    def __post_init__(self) -> None:
        o = "road"
        t = np.asarray(self.t, dtype=float)
        zr = np.asarray(self.zr, dtype=float)
        if t.ndim != 1 or zr.ndim != 1 or t.shape != zr.shape:
            _fail(o, "zr", f"shape {zr.shape}", f"1-D with the shape of t {t.shape}")
        if t.size < 2:
            _fail(o, "t", f"{t.size} rows", ">= 2 rows")
        for name, arr in (("t", t), ("zr", zr)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                _fail(o, name, f"{arr[bad[0]]} at row {bad[0]}", "finite")
        dec = np.flatnonzero(np.diff(t) <= 0)
        if dec.size:
            _fail(o, "t", f"t[{dec[0] + 1}] = {t[dec[0] + 1]} after {t[dec[0]]}",
                  "strictly increasing")
        if self.zr_dot is None:
            zd = np.gradient(zr, t)
        else:
            zd = np.asarray(self.zr_dot, dtype=float)
            if zd.shape != t.shape:
                _fail(o, "zr_dot", f"shape {zd.shape}", f"the shape of t {t.shape}")
            bad = np.flatnonzero(~np.isfinite(zd))
            if bad.size:
                _fail(o, "zr_dot", f"{zd[bad[0]]} at row {bad[0]}", "finite")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "zr", zr)
        object.__setattr__(self, "zr_dot", zd)


@dataclass(frozen=True)
class Disturbance:
    """Sprung-mass disturbance of Table 5: :math:`w = a_1\\sin 2\\pi f_1 t + a_2\\sin 2\\pi f_2 t`.

    The paper's :math:`w = \\sin 3\\pi t + 0.2\\sin 30\\pi t` is read as an
    acceleration [m/s^2] of the sprung mass, i.e. a force :math:`m_s w`
    (``kind="acceleration"``, :doc:`reading 3 </readings>`); ``kind="force"`` applies it as a force
    in newtons, which leaves the passive RMS unchanged to three digits.
    """

    enabled: bool = False
    a1: float = 1.0
    f1: float = 1.5
    a2: float = 0.2
    f2: float = 15.0
    kind: str = "acceleration"

    def __post_init__(self) -> None:
        o = "disturbance"
        _finite(o, self)
        _nonnegative(o, self, "f1", "f2")
        _choice(o, self, "kind", ("acceleration", "force"))
        if not isinstance(self.enabled, (bool, np.bool_)):
            _fail(o, "enabled", self.enabled, "True or False")


Road = RandomRoad | BumpRoad | SineRoad | FileRoad
