"""Named controller parameter sets and parameter files (``--params``).
"""
from __future__ import annotations

import json
import os

from .scenario import paper_scenario

__all__ = ["PRESETS", "CONTROLLER_PRESETS", "preset", "controller_preset", "load_params"]


# --------------------------------------------------------------------------
# Controller parameter presets (``--params``)
# --------------------------------------------------------------------------
#: Named controller parameter sets of the proposed controller: ``"paper"``
#: (the printed sets, no overrides) and sets found by ``ppfctl tune``, package
#: data with the command that produced it: ``"tuned"`` (random road, searched
#: with a tyre-load limit of 0.9), ``"tuned95"`` (random road, 0.95) and
#: ``"tuned-bumpsine"`` (bump and sine roads from their initial state, where
#: Theorem 1's initial condition holds).
PRESETS = {"paper": None, "tuned": "data/tuned_random.json",
           "tuned95": "data/tuned95_random.json",
           "tuned-bumpsine": "data/tuned_bumpsine.json"}

#: Shipped parameter sets of a registered controller other than the paper's:
#: each file names its ``controller``, its kernel ``parameters`` and the
#: scenario ``overrides`` it was designed with (:func:`controller_preset`).
CONTROLLER_PRESETS = {"ppfh2": "data/ppfh2_random.json"}


def _params_record(text: str, source: str) -> dict:
    """The ``overrides`` of a parameter file's JSON text, checked."""
    try:
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"params = {source!r} is invalid: not JSON ({exc.msg} at line "
                         f"{exc.lineno})") from None
    if not isinstance(record, dict) or not isinstance(record.get("overrides"), dict):
        raise ValueError(f"params = {source!r} is invalid: must be a JSON object with an "
                         "'overrides' object of dotted keys (as ppfctl tune writes)")
    overrides = record["overrides"]
    # every key and value must make a valid scenario before anything runs
    paper_scenario("random").with_overrides(overrides)
    return overrides


def preset(name: str = "tuned") -> dict:
    """The dotted overrides of a named controller parameter set.

    Parameters
    ----------
    name : {"paper", "tuned", "tuned95", "tuned-bumpsine"}
        ``"paper"``: the printed sets of Sec. 4 (no overrides; the default of
        every command). The others (:data:`PRESETS`) are sets found by
        ``ppfctl tune``, shipped in ``ppfctl/data/`` (each file records its
        command and the road it was tuned on): ``"tuned"`` and ``"tuned95"``
        for the random road, ``"tuned-bumpsine"`` for the bump and sine roads.

    Returns
    -------
    dict
        Dotted keys for :meth:`~ppfctl.params.scenario.Scenario.with_overrides` (``controller.*``).

    Raises
    ------
    ValueError
        An unknown name.

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.params.presets import preset
    >>> preset("paper")
    {}
    >>> scn = paper_scenario("random").with_overrides(preset("tuned"))
    >>> scn.controller.k3 != paper_scenario("random").controller.k3
    True
    """
    if name not in PRESETS:
        raise ValueError(f"preset = {name!r} is invalid: must be one of "
                         + ", ".join(repr(p) for p in PRESETS))
    if PRESETS[name] is None:
        return {}
    from importlib import resources

    text = resources.files("ppfctl").joinpath(PRESETS[name]).read_text()
    return _params_record(text, name)


def controller_preset(name: str) -> tuple[str, dict]:
    """``(controller, overrides)`` of a shipped set of :data:`CONTROLLER_PRESETS`.

    The overrides are the controller's parameters as ``controller.<name>``
    keys (checked by its spec when a run is made) and the scenario's own.

    Examples
    --------
    >>> from ppfctl.params.presets import controller_preset
    >>> controller, overrides = controller_preset("ppfh2")
    >>> controller, overrides["reference.mu1"]
    ('ppf-h2', 300.0)
    """
    if name not in CONTROLLER_PRESETS:
        raise ValueError(f"preset = {name!r} is invalid: must be one of "
                         + ", ".join(repr(p) for p in CONTROLLER_PRESETS))
    from importlib import resources

    record = json.loads(resources.files("ppfctl").joinpath(CONTROLLER_PRESETS[name]).read_text())
    overrides = {f"controller.{k}": float(v) for k, v in record["parameters"].items()}
    return record["controller"], overrides | dict(record.get("overrides", {}))


def load_params(spec: str) -> dict:
    """Overrides of ``--params``: a preset name or a ``params.json`` file.

    Parameters
    ----------
    spec : str
        A name of :data:`PRESETS` (:func:`preset`) or the path of a JSON file
        with an ``"overrides"`` object, such as ``DIR/params.json`` of
        ``ppfctl tune``.

    Raises
    ------
    ValueError
        A missing or unreadable file, bad JSON, or an override that is not a
        valid parameter (the message names the file and the rule).
    """
    if spec in PRESETS:
        return preset(spec)
    if not os.path.isfile(spec):
        raise ValueError(f"params = {spec!r} is invalid: must be "
                         + ", ".join(repr(p) for p in PRESETS) + " or an existing file")
    try:
        with open(spec) as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"params = {spec!r} is invalid: cannot read it ({exc})") from None
    return _params_record(text, spec)
