"""The claim registry and the generic checks every claim module uses.

A claim is a :class:`Spec`: the paper's statement as a value (SymPy
expressions, numbers), a check that computes the status *from that value*,
and a mutation of the value (a sign flipped, a term dropped, a factor
changed) that the same check must answer with the opposite verdict. The tests
feed every check its mutation; ``ppfctl prove`` runs every check.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import sympy as sp

STATUSES = ("proved", "refuted", "numeric", "undecided")


@dataclass
class Claim:
    """One checked statement of the paper.

    Attributes
    ----------
    id : str
        Short name (``"eq20"``, ``"units_eq36"``).
    equation : str
        Where the paper states it (``"eq. (20)"``, ``"Remark 4"``).
    statement : str
        What the paper claims.
    status : {"proved", "refuted", "numeric", "undecided"}
        Computed by the claim's check.
    evidence : str
        The expressions or numbers that decide it; for a refutation a
        counterexample or the corrected form.
    action : str
        What ppfctl does about it.
    data : dict
        Machine-readable values (for tests and reports). Numeric claims carry
        ``holds``.
    """

    id: str
    equation: str
    statement: str
    status: str = "undecided"
    evidence: str = ""
    action: str = ""
    data: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """``{id, equation, statement, status, evidence, action}`` (``ppfctl prove --json``)."""
        return {"id": self.id, "equation": self.equation, "statement": self.statement,
                "status": self.status, "evidence": self.evidence, "action": self.action}

    @property
    def verdict(self) -> str:
        """The status, or for a numeric claim ``"holds"`` / ``"fails"``."""
        if self.status == "numeric":
            return "holds" if self.data.get("holds") else "fails"
        return self.status


@dataclass(frozen=True)
class Verdict:
    """What a check returns."""

    status: str
    evidence: str
    data: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Spec:
    """A registered claim: statement value, check and mutation.

    ``check(statement())`` gives the paper's verdict; ``check(mutate(statement()))``
    must give the opposite one (tested for every claim).
    """

    id: str
    equation: str
    text: str
    action: str
    statement: Callable[[], Any]
    check: Callable[[Any], Verdict]
    mutate: Callable[[Any], Any]

    def run(self, stmt: Any = None) -> Claim:
        """Check ``stmt`` (default the paper's statement); a failing check is undecided."""
        try:
            v = self.check(self.statement() if stmt is None else stmt)
        except Exception as exc:  # noqa: BLE001 - a check that cannot finish decides nothing
            v = Verdict("undecided", f"the check raised {type(exc).__name__}: {exc}")
        if v.status not in STATUSES:
            raise RuntimeError(f"claim {self.id} returned status {v.status!r}")
        return Claim(self.id, self.equation, self.text, v.status, v.evidence, self.action,
                     dict(v.data))


#: Every claim, in report order (filled by the topic modules at import).
REGISTRY: dict[str, Spec] = {}


def claim(id: str, equation: str, text: str, action: str, *,
          check: Callable[[Any], Verdict], mutate: Callable[[Any], Any]):
    """Register the decorated statement builder as claim ``id``."""
    def deco(build: Callable[[], Any]) -> Callable[[], Any]:
        if id in REGISTRY:
            raise RuntimeError(f"claim {id} registered twice")
        REGISTRY[id] = Spec(id, equation, text, action, build, check, mutate)
        return build
    return deco


# --------------------------------------------------------------------------
# Generic checks
# --------------------------------------------------------------------------
def _probe_atoms(expr) -> list:
    """Derivatives first, then applied functions, then symbols: independent at a point.

    Sorted by name within each group: SymPy's ``atoms`` is a set, whose order
    changes with Python's hash seed, and the probed point (and so the evidence
    text) must not.
    """
    ders = sorted(expr.atoms(sp.Derivative), key=lambda d: (-sp.count_ops(d), str(d)))
    funcs = sorted(expr.atoms(sp.core.function.AppliedUndef), key=str)
    return ders + funcs + sorted(expr.free_symbols - {sp.Symbol("t", real=True)}, key=str)


def probe(expr, seed: int = 0, n: int = 4) -> list[tuple[dict, float]]:
    """Values of ``expr`` at ``n`` random points (positive symbols get positive values)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        e = expr
        point = {}
        for a in _probe_atoms(expr):
            val = float(rng.uniform(0.2, 1.7))
            if not (getattr(a, "is_positive", False)) and rng.random() < 0.5:
                val = -val
            point[a] = sp.Float(round(val, 3))
            e = e.subs(a, point[a])
        out.append(({str(k): float(v) for k, v in point.items()}, complex(sp.N(e))))
    return out


def identity(lhs, rhs, name: str = "difference") -> Verdict:
    """``lhs == rhs``: proved if SymPy reduces the difference to 0, refuted at a
    random point where it is not 0, else undecided."""
    diff = sp.simplify(sp.together(sp.expand(lhs - rhs)))
    if diff == 0:
        return Verdict("proved", f"the {name} simplifies to 0", {"difference": "0"})
    for point, val in probe(diff):
        if abs(val) > 1e-9:
            short = ", ".join(f"{k} = {v:g}" for k, v in list(point.items())[:6])
            shown = str(sp.factor(diff))
            if len(shown) > 240:
                shown = f"a non-zero expression ({len(shown)} characters)"
            return Verdict("refuted", f"the {name} is {shown}, not 0 (e.g. "
                           f"{val.real:.4g} at {short})",
                           {"difference": str(diff), "counterexample": point})
    return Verdict("undecided", f"the {name} {diff} neither simplifies to 0 nor is "
                   "non-zero at the probed points", {"difference": str(diff)})


def sampled_counterexample(fn: Callable[..., float], bounds: list[tuple[float, float]],
                           n: int = 4000, seed: int = 0):
    """First sample where ``fn(*x) < 0`` (or None): a counterexample search."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    for x in rng.uniform(lo, hi, size=(n, len(bounds))):
        v = fn(*x)
        if math.isfinite(v) and v < -1e-12:
            return [float(q) for q in x], float(v)
    return None


@functools.lru_cache(maxsize=None)
def passive_run():
    """The passive suspension, random road at 100 km/h, seed 0, 50 s (shared by claims)."""
    from ...simulation.simulate import simulate
    return simulate("random", "passive", speed_kmh=100, duration=50.0)


@functools.lru_cache(maxsize=None)
def road_bounds(name: str) -> tuple[float, float]:
    """``(max|z_r|, max|dz_r/dt|)`` of a paper road: ``"random"`` (100 km/h, seed 0,
    50 s), ``"bump"`` (eq. 58, 40 km/h) or ``"sine"``, from :mod:`ppfctl.blocks.roads`."""
    from ...params.scenario import paper_scenario
    from ...blocks.roads import road_profile

    scn = paper_scenario(name)
    duration = 50.0 if name == "random" else scn.duration
    t = np.arange(0.0, duration + 1e-12, 1e-4)
    zr, zr_dot = road_profile(scn.road, t, duration)
    return float(np.max(np.abs(zr))), float(np.max(np.abs(zr_dot)))


def fmt(x: float, digits: int = 4) -> str:
    """A number for evidence text."""
    return f"{x:.{digits}g}"
