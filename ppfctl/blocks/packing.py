"""The packed parameter vector of a block, described by one tuple of labels.

A block's python-control ``params`` are named keys (``"road.amplitude"``,
``"plant.m_s"``, ...); its compiled kernels read one float vector. A
:class:`PackedLayout` states the order once: the vector holds the block's keys
in the order of ``PackedLayout.keys`` (an option string coded as a float,
a funnel's eight numbers in a row), then the quantities derived from them
(``PackedLayout.derived``). The kernels' indices are
:meth:`PackedLayout.offset` of a label, taken at import time (numba freezes
them as constants), so the key a python-control user overrides and the entry
the compiled engine reads cannot drift apart.

Plain values and NumPy, no numba.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping

import numpy as np

__all__ = ["PackedLayout"]


class PackedLayout:
    """The labels of a block's packed parameter vector.

    Parameters
    ----------
    keys : sequence of str
        The block's parameter keys (without the block's prefix), in packed order.
    widths : mapping, optional
        Numbers a key packs (default 1); None: as many as the value has (an
        array whose length is the run's, e.g. the held noise samples). Every
        offset after such a key depends on the run, so :meth:`offset` refuses it.
    derived : sequence of str
        Labels of the entries computed from the keys, packed after them.
    optional : sequence of str
        Keys a block may leave out (packed as zeros, e.g. the FAC's funnel
        when it has none).

    Examples
    --------
    >>> from ppfctl.blocks.packing import PackedLayout
    >>> lay = PackedLayout(("k", "ppf", "u_max"), widths={"ppf": 2})
    >>> lay.offset("u_max"), lay.size
    (3, 4)
    >>> lay.pack({"c.k": 2.0, "c.ppf": (0.1, 0.2), "c.u_max": None}, "c",
    ...          codes={"u_max": lambda v: v or 0.0})
    array([2. , 0.1, 0.2, 0. ])
    """

    def __init__(self, keys: Iterable[str], *, widths: Mapping[str, int | None] | None = None,
                 derived: Iterable[str] = (), optional: Iterable[str] = ()) -> None:
        self.keys = tuple(keys)
        self.derived = tuple(derived)
        self.optional = tuple(optional)
        widths = dict(widths or {})
        unknown = set(widths) - set(self.keys)
        if unknown or not set(self.optional) <= set(self.keys):
            raise ValueError(f"widths/optional name {sorted(unknown)} or {self.optional}: "
                             f"must be among the keys {self.keys}")
        self.widths = {k: widths.get(k, 1) for k in self.keys}
        self.labels = self.keys + self.derived
        self._offsets: dict[str, int] = {}
        at: int | None = 0
        for label in self.labels:
            if at is None:
                break
            self._offsets[label] = at
            w = self.widths.get(label, 1)
            at = None if w is None else at + w
        #: Length of the packed vector; None when a key's width is the run's.
        self.size = at

    def offset(self, label: str) -> int:
        """Index of `label`'s first number in the packed vector."""
        if label not in self._offsets:
            raise ValueError(f"label = {label!r} is invalid: must be one of "
                             f"{tuple(self._offsets)} (the labels at a fixed offset)")
        return self._offsets[label]

    def keyed(self, prefix: str, values: Mapping[str, Any]) -> dict:
        """The block's ``params``: ``{prefix.key: values[key]}`` in ``keys``' order
        (an optional key missing from `values` is left out)."""
        return {f"{prefix}.{k}": values[k] for k in self.keys
                if k in values or k not in self.optional}

    def pack(self, params: Mapping, prefix: str, *,
             codes: Mapping[str, Callable[[Any], Any]] | None = None,
             derived: Mapping[str, float] | None = None) -> np.ndarray:
        """The packed vector of the keys ``prefix.key`` of `params`.

        Parameters
        ----------
        params : mapping
            A python-control ``params`` dict (other blocks' keys are ignored).
        prefix : str
            The block's name.
        codes : mapping, optional
            Per key, the function that turns its value into numbers (an
            option string into its float code).
        derived : mapping, optional
            The value of each ``derived`` label.

        Raises
        ------
        KeyError
            A key (not optional) is missing from `params`.
        ValueError
            A key's value has the wrong number of numbers.
        """
        codes = codes or {}
        derived = derived or {}
        if self.size is None:  # arrays of the run's length: joined as arrays
            parts = [np.asarray(self._value(params, prefix, k, codes), dtype=float).ravel()
                     for k in self.keys]
            parts.append(np.array([derived[d] for d in self.derived], dtype=float))
            return np.concatenate(parts)
        # a list of floats made into one array: the python-control blocks pack
        # at every evaluation of the diagram
        out: list = []
        for key in self.keys:
            v = self._value(params, prefix, key, codes)
            if self.widths[key] == 1:
                out.append(v)
            else:
                out.extend(v)
        out.extend(derived[d] for d in self.derived)
        return np.array(out, dtype=float)

    def _value(self, params: Mapping, prefix: str, key: str, codes: Mapping):
        """The (coded) value of one key, its width checked."""
        name = f"{prefix}.{key}"
        w = self.widths[key]
        if name not in params and key in self.optional:
            return 0.0 if w == 1 else np.zeros(w)
        v = params[name]
        if key in codes:
            v = codes[key](v)
        if w is None:
            return v
        seq = isinstance(v, (tuple, list, np.ndarray))
        if seq != (w > 1) or (seq and len(v) != w):
            raise ValueError(f"{name} has {len(v) if seq else 1} numbers: must have {w}")
        return v
