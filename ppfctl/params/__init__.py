"""The parameter sets: what every other layer reads, and the one that imports none.

Frozen dataclasses whose ``__post_init__`` checks every value (a bad value is a
:class:`ValueError` naming it and the rule), the paper's scenarios and the
dotted-key overrides on them, and the shipped presets. A subpackage of its
own because it is the bottom layer: blocks, loop, engine and studies all take a
:class:`~ppfctl.params.scenario.Scenario`, and nothing here imports them.
"""
