"""``optional-toctree``: a toctree whose entries may not exist (yet).

Pages that parallel work adds (``docs/comfort.md`` of the comfort metrics)
are listed here; an entry whose document is absent is left out instead of
failing the ``-W`` build, and appears as soon as the page does. Use the
ordinary ``toctree`` for pages that must exist.
"""
from __future__ import annotations

from docutils.statemachine import StringList
from sphinx.directives.other import TocTree
from sphinx.util import docname_join


class OptionalTocTree(TocTree):
    def run(self):
        keep = [line for line in self.content
                if not line.strip()
                or docname_join(self.env.docname, line.strip()) in self.env.found_docs]
        self.content = StringList(keep, source=self.content.source(0) if self.content else "")
        if not any(line.strip() for line in keep):
            return []
        return super().run()


def setup(app):
    app.add_directive("optional-toctree", OptionalTocTree)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
