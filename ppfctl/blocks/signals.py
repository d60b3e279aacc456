"""The names of every block's signals: the plant's, the reference's, the
roads' and the controllers'.

Plain tuples, no numba: the registry, the command line and the engine's
layout read them without compiling a block. Each block module
(:mod:`ppfctl.blocks.plant`, ...) builds its python-control system with them,
and the engine takes its offsets from them, in the order of
:func:`ppfctl.closed_loop`.
"""
from __future__ import annotations

__all__ = ["PLANT_STATES", "PLANT_INPUTS", "PLANT_OUTPUTS", "REFERENCE_STATES",
           "REFERENCE_INPUTS", "REFERENCE_OUTPUTS", "ROAD_OUTPUTS", "CONTROLLER_INPUTS",
           "PROPOSED_OUTPUTS", "PASSIVE_OUTPUTS", "FAC_OUTPUTS", "FAC_PPF_OUTPUTS",
           "HELD_OUTPUTS", "ROAD_KINDS"]

PLANT_STATES = ("x1", "x2", "x3", "x4")
PLANT_INPUTS = ("u", "zr", "zr_dot", "w")
#: Outputs: states, deflection z1 = zs - zu and its rate z2, the two
#: accelerations, spring and damper forces, tyre force F_t + F_b and the
#: tyre-load ratio (F_t + F_b) / ((m_s + m_u) g) of eq. (4).
PLANT_OUTPUTS = ("x1", "x2", "x3", "x4", "z1", "z2", "zs_ddot", "zu_ddot",
                 "F_s", "F_d", "F_tyre", "tyre_load_ratio")
REFERENCE_STATES = ("y1", "y2")
REFERENCE_INPUTS = ("a_base",)
REFERENCE_OUTPUTS = ("y1", "y2")
ROAD_OUTPUTS = ("zr", "zr_dot")
#: The road kinds' codes: the compiled engine's ``kinds[0]`` and the road
#: acceleration block's ``kind`` (:mod:`ppfctl.blocks.roads`).
ROAD_KINDS = {"random": 0, "bump": 1, "sine": 2, "file": 3}
#: Measured signals every feedback controller receives.
CONTROLLER_INPUTS = PLANT_STATES + REFERENCE_OUTPUTS
PROPOSED_OUTPUTS = ("u", "u1", "u2", "e1", "e2", "e3", "xi1", "xi2", "xi3",
                    "eps1", "eps2", "eps3")
PASSIVE_OUTPUTS = ("u",)
FAC_OUTPUTS = ("u", "e1", "e2", "fls")
#: Outputs of the FAC with PPF: s1, s2 of eq. (45) and the normalised error.
FAC_PPF_OUTPUTS = ("u", "s1", "s2", "fls", "xi1")
HELD_OUTPUTS = ("u",)
