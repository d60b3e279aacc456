"""Wrapping the plain block functions as :class:`control.NonlinearIOSystem`.

Every block's dynamics are functions ``f(t, x, u, p)`` of a packed parameter
vector ``p``; python-control calls ``f(t, x, u, params)`` with the merged
parameter dict of the whole diagram. :func:`make_block` bridges the two, so
that each block module only states its signals and functions.
"""
from __future__ import annotations

from typing import Callable, Mapping

import control
import numpy as np

__all__ = ["make_block"]


def make_block(update: Callable | None, output: Callable,
               pack: Callable[[Mapping], np.ndarray], *, name: str, inputs,
               outputs, states=None, params: dict | None = None
               ) -> control.NonlinearIOSystem:
    """A :class:`control.NonlinearIOSystem` calling ``update``/``output`` with ``pack(params)``.

    ``update=None`` makes a static block (no states).
    """
    def outfcn(t, x, u, prm):
        return output(float(t), np.asarray(x, dtype=float), np.asarray(u, dtype=float),
                      pack(prm))

    if update is None:
        return control.NonlinearIOSystem(None, outfcn, inputs=inputs, outputs=outputs,
                                         name=name, params=params)

    def updfcn(t, x, u, prm):
        return update(float(t), np.asarray(x, dtype=float), np.asarray(u, dtype=float),
                      pack(prm))

    return control.NonlinearIOSystem(updfcn, outfcn, inputs=inputs, outputs=outputs,
                                     states=states, name=name, params=params)
