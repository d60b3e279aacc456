"""Running the loop: the public :func:`~ppfctl.simulate`, its result type, and
continuous and sampled runs on either engine.

Named ``simulation``, not ``simulate``: ``ppfctl.simulate`` is the public
function, and a subpackage of that name would be shadowed by it (``import
ppfctl.simulate.x as m`` would resolve ``ppfctl.simulate`` to the function).
"""
