"""
Check a claim of the paper symbolically
=======================================

:mod:`ppfctl.analysis.symbolic` checks the paper's claims with SymPy; ``ppfctl prove``
prints them and the errata page is generated from them. Here one claim is
taken apart by hand: is eq. (12),
:math:`\\varepsilon = \\ln\\frac{\\delta_L + \\xi}{\\delta_U - \\xi}`, the
inverse of the transformation :math:`S` of eq. (11)?
"""
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from ppfctl.blocks.ppf import S, transform
from ppfctl.analysis.symbolic import check_claims

# %%
# By hand, with SymPy
# -------------------
xi, eps = sp.symbols("xi epsilon", real=True)
dL, dU = sp.symbols("delta_L delta_U", positive=True)
S_sym = (dU * sp.exp(eps) - dL * sp.exp(-eps)) / (sp.exp(eps) + sp.exp(-eps))   # eq. (11)
eq12 = sp.log((dL + xi) / (dU - xi))                                            # eq. (12)
print("S(eq12) - xi        =", sp.simplify(S_sym.subs(eps, eq12) - xi))
print("S(eq12 / 2) - xi    =", sp.simplify(S_sym.subs(eps, eq12 / 2) - xi))
print("solve S(eps) = xi   :", sp.solve(sp.Eq(S_sym, xi), eps))

# %%
# So the exact inverse is half of eq. (12). The printed form is still a valid
# barrier (monotone and onto the real line), so the controller works with
# either; ``controller.transform = "exact"`` selects the exact one.

# %%
# The same claim in ppfctl
# ------------------------
claims = {c.id: c for c in check_claims()}
c = claims["eq12"]
print(c.id, c.status)
print(c.statement)
print(c.evidence)

# %%
# Every claim, with its status:
for c in claims.values():
    print(f"{c.id:8s} {c.status:8s} {c.statement}")

# %%
# Numerically, with the compiled functions the controller uses
# ------------------------------------------------------------
x = np.linspace(-0.999, 0.999, 401)
printed = [S(transform(v, 1.0, 1.0, False), 1.0, 1.0) for v in x]
exact = [S(transform(v, 1.0, 1.0, True), 1.0, 1.0) for v in x]
fig, ax = plt.subplots(figsize=(5, 4))
ax.plot(x, x, color="k", lw=0.6, label=r"$\xi$")
ax.plot(x, printed, label=r"$S(\varepsilon_{12}(\xi))$, eq. (12) as printed")
ax.plot(x, exact, "--", label=r"$S(\varepsilon_{12}(\xi)/2)$, exact inverse")
ax.set_xlabel(r"$\xi$")
ax.legend(fontsize=8)
ax.set_title("Is eq. (12) the inverse of eq. (11)?")
fig.tight_layout()
plt.show()
