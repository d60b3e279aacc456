"""The results files of the studies: JSON of NumPy values and append-only logs.

A sweep's ``results.jsonl`` and a tuning's ``runs.jsonl`` are appended one line
per run, so that a killed command loses at most the line it was writing;
:func:`drop_partial_line` removes that line before the log is read again.
"""
from __future__ import annotations

import numpy as np

__all__ = ["json_default", "drop_partial_line"]


def json_default(v):
    """``default=`` of ``json.dump`` for NumPy scalars (their Python value).

    Raises
    ------
    TypeError
        Anything else, as ``json.dump`` does.

    Examples
    --------
    >>> import json
    >>> import numpy as np
    >>> from ppfctl.studies.records import json_default
    >>> json.dumps({"x": np.float64(0.5), "ok": np.bool_(True)}, default=json_default)
    '{"x": 0.5, "ok": true}'
    """
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.bool_):
        return bool(v)
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")


def drop_partial_line(path: str) -> None:
    """Drop a partial last line left by a killed writer of the log at `path`."""
    with open(path, "rb+") as fh:
        data = fh.read()
        if data and not data.endswith(b"\n"):
            fh.truncate(data.rfind(b"\n") + 1)
