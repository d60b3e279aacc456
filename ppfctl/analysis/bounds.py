"""The numeric bound of Lemma 1 that the verification checks runs against.

Plain arithmetic on the reference's parameters (no SymPy): the symbolic
checks of :mod:`ppfctl.analysis.symbolic` verify its derivation, and
:func:`ppfctl.analysis.verify.verify` compares a run's :math:`|\\ddot z_u|`
with it.
"""
from __future__ import annotations

import math

from ..params.model import BioinspiredParams

__all__ = ["lemma1_bound"]


def lemma1_bound(ref: BioinspiredParams | None = None, y_norm: float | None = None) -> dict:
    """Lemma 1's constants for Table 2 and the admissible bound on :math:`|\\ddot z_u|`.

    :math:`\\vartheta = (L_1 + L_2)/(2 L_1 L_2)`,
    :math:`\\zeta = \\min\\{\\mu_1 k_v/M^2, (\\mu_1/M + 2\\mu_2 n_x\\vartheta)/M\\}` and
    :math:`\\delta \\le \\zeta\\|\\bar y\\|_2/\\sqrt{(\\mu_1/M)^2 + 4}`, with
    :math:`\\|\\bar y\\|` at most its domain's radius
    :math:`\\min(L_1\\sin\\theta_1, L_1(1 - \\sin\\theta_1))` unless given.

    Parameters
    ----------
    ref : BioinspiredParams, optional
        Table 2 by default.
    y_norm : float, optional
        :math:`\\|\\bar y\\|_2`; default the domain radius.

    Returns
    -------
    dict
        ``vartheta, zeta, y_radius, delta`` (SI numbers; Lemma 1 mixes units, see
        claim ``units_lemma1``).

    Examples
    --------
    >>> from ppfctl.analysis.bounds import lemma1_bound
    >>> round(lemma1_bound()["vartheta"], 6)
    7.5
    """
    ref = BioinspiredParams() if ref is None else ref
    vt = (ref.L1 + ref.L2) / (2 * ref.L1 * ref.L2)
    zeta = min(ref.mu1 / ref.M ** 2 * ref.k_v,
               (ref.mu1 / ref.M + 2 * ref.mu2 * ref.n_x * vt) / ref.M)
    radius = min(ref.L1 * math.sin(ref.theta1), ref.L1 * (1 - math.sin(ref.theta1)))
    y_norm = radius if y_norm is None else y_norm
    delta = zeta * y_norm / math.sqrt((ref.mu1 / ref.M) ** 2 + 4)
    return {"vartheta": vt, "zeta": zeta, "y_radius": radius, "delta": delta}
