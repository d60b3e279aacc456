"""Write the API reference pages from the package's ``__all__`` lists.

At ``builder-inited`` (before Sphinx looks for source files) this writes
``docs/api/ppfctl.rst`` (the package: the names of ``import ppfctl`` and the
modules) and one ``docs/api/ppfctl.<subpackage>.<module>.rst`` per public
module or subpackage, at any depth: an
autosummary table of the module's ``__all__`` and the autodoc entry of each
name. ``docs/api/`` is generated and git-ignored; a new module (or a name added
to an ``__all__``) appears without editing any page.

Names are documented where they are defined: ``ppfctl.simulate`` (the
function) is :func:`ppfctl.simulation.simulate.simulate`, and the package page links to
it, so that nothing is described twice.
"""
from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path


def public_modules(package) -> list[str]:
    """Full names of the package's modules and subpackages, at any depth, none
    of whose parts starts with ``_``."""
    return sorted(m.name for m in pkgutil.walk_packages(package.__path__, f"{package.__name__}.")
                  if not any(part.startswith("_") for part in m.name.split(".")))


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj):   # numba dispatchers included
        return "function"
    return "data"


def _title(text: str) -> list[str]:
    return [text, "=" * len(text), ""]


def module_page(modname: str) -> str:
    mod = importlib.import_module(modname)
    names = list(getattr(mod, "__all__", []))
    kinds = {n: _kind(getattr(mod, n)) for n in names}
    order = ("class", "exception", "function", "data")
    ordered = [n for k in order for n in names if kinds[n] == k]
    lines = _title(modname) + [f".. automodule:: {modname}", ""]
    if ordered:
        lines += [f".. rubric:: Public names (``{modname}.__all__``)", "",
                  ".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   {n}" for n in ordered] + [""]
    for n in ordered:
        full = f"{modname}.{n}"
        if kinds[n] == "class":
            lines += [f".. autoclass:: {full}", "   :members:", "   :show-inheritance:", ""]
        elif kinds[n] == "exception":
            lines += [f".. autoexception:: {full}", "   :show-inheritance:", ""]
        elif kinds[n] == "function":
            lines += [f".. autofunction:: {full}", ""]
        else:
            lines += [f".. autodata:: {full}", ""]
    return "\n".join(lines)


def package_page(package) -> str:
    name = package.__name__
    lines = _title(name) + [f".. automodule:: {name}", "",
                            f".. rubric:: Names of ``import {name}``", "",
                            "Each is documented in the module that defines it.", "",
                            ".. list-table::", "   :widths: 25 75", ""]
    for n in package.__all__:
        obj = getattr(package, n)
        role = "class" if inspect.isclass(obj) else "func"
        lines += [f"   * - :{role}:`{name}.{n} <{obj.__module__}.{n}>`",
                  f"     - {_summary(obj)}"]
    # not an autosummary: ``ppfctl.simulate`` would resolve to the function
    lines += ["", ".. rubric:: Modules", "", ".. list-table::", "   :widths: 25 75", ""]
    for m in public_modules(package):
        lines += [f"   * - :mod:`{m}`", f"     - {_summary(importlib.import_module(m))}"]
    lines.append("")
    return "\n".join(lines)


def _summary(obj) -> str:
    """First sentence of a docstring, on one line, roles as literal text.

    (The cross-references of a docstring are relative to its own module; out
    of that context they would not resolve.)
    """
    doc = inspect.getdoc(obj) or ""
    para = " ".join(doc.split("\n\n", 1)[0].split())
    end = para.find(". ")
    para = para if end < 0 else para[:end + 1]
    para = re.sub(r":(?:func|class|meth|mod|data|attr|obj):`~?([^`<]*?)(?: <[^`]*>)?`",
                  lambda m: f"``{m.group(1).split('.')[-1] if '~' in m.group(0) else m.group(1)}``",
                  para)
    return para


def resolve_reexport(app, env, node, contnode):
    """Resolve ``ppfctl.X`` (a name of ``import ppfctl``) to where X is documented."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    package = importlib.import_module(app.config.apipages_package)
    head, _, tail = target.partition(".")
    if head != package.__name__ or "." in tail or tail not in package.__all__:
        return None
    canonical = f"{getattr(package, tail).__module__}.{tail}"
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                               canonical, node, contnode)


def write_pages(app) -> None:
    package = importlib.import_module(app.config.apipages_package)
    out = Path(app.srcdir) / "api"
    out.mkdir(exist_ok=True)
    pages = {f"{package.__name__}.rst": package_page(package)}
    for m in public_modules(package):
        pages[f"{m}.rst"] = module_page(m)
    for old in out.glob("*.rst"):
        if old.name not in pages:
            old.unlink()
    for fname, text in pages.items():
        path = out / fname
        if not path.exists() or path.read_text() != text:   # keep mtimes: no rebuilds
            path.write_text(text)


def setup(app):
    app.add_config_value("apipages_package", "ppfctl", "env")
    app.connect("builder-inited", write_pages)
    app.connect("missing-reference", resolve_reexport)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
