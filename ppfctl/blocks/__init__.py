"""The model's blocks: the plant, the bioinspired reference, the funnels, the roads
and the controllers, each as plain functions on floats and packed vectors.

Each block states its dynamics once; :mod:`ppfctl.blocks.nlsys` wraps them as
python-control systems and :mod:`ppfctl.jit` compiles the very same functions
for the engine. Their signal names are apart, in :mod:`ppfctl.blocks.signals`,
so that what only needs the names (the registry, the command line) does not
compile the blocks. A subpackage because these are the paper's
equations and nothing else: they depend on :mod:`ppfctl.params` only, and the
loop, the engine and the analysis build on them.
"""
