"""Sphinx roles written in reST syntax inside Markdown pages.

Generated Markdown (``docs/errata.md`` from ``ppfctl prove --errata``) may
write a cross-reference the reST way, ``:mod:`ppfctl.symbolic```. MyST would
show that as text; this ``source-read`` hook turns it into MyST's
``{mod}`ppfctl.symbolic``` for the build, leaving the file itself as
generated (and readable on a code host).
"""
from __future__ import annotations

import re

_ROLE = re.compile(r"(?<![\w{}`]):(mod|func|class|meth|data|attr|obj|exc|doc|ref):`")


def _convert(app, docname, source):
    if str(app.env.doc2path(docname)).endswith(".md"):
        source[0] = _ROLE.sub(r"{\1}`", source[0])


def setup(app):
    app.connect("source-read", _convert)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
