"""Checks of the built HTML documentation (``docs/_build/html``).

Skipped when the docs have not been built; ``.ci/run`` builds them and then
runs this file. Build first with::

    python -m sphinx -W --keep-going -b html docs docs/_build/html
"""
from __future__ import annotations

import importlib
import os
import pkgutil
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
HTML = Path(os.environ.get("PPFCTL_DOCS_HTML", DOCS / "_build" / "html"))

if not (HTML / "index.html").is_file():
    pytest.skip(f"documentation not built ({HTML} has no index.html)", allow_module_level=True)

#: Built pages that are not documents of ours (Sphinx's own), checked for links only.
SPECIAL = {"genindex.html", "search.html", "py-modindex.html"}


class _Page(HTMLParser):
    """Collect ids, link targets, image sources, scripts, math and headings."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids, self.hrefs, self.imgs, self.scripts = set(), [], [], []
        self.math = 0
        self.h1 = 0
        self.text_len = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and a.get("href"):
            self.hrefs.append(a["href"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        if tag == "link" and a.get("href") and a.get("rel") in ("stylesheet", "icon"):
            self.hrefs.append(a["href"])
        if tag == "img" and a.get("src"):
            self.imgs.append(a["src"])
        if tag == "script" and a.get("src"):
            self.scripts.append(a["src"])
        if "math" in (a.get("class") or "").split():
            self.math += 1
        if tag == "h1":
            self.h1 += 1

    def handle_data(self, data):
        self.text_len += len(data.strip())


_CACHE: dict[Path, _Page] = {}


def parse(path: Path) -> _Page:
    if path not in _CACHE:
        p = _Page()
        p.feed(path.read_text(encoding="utf-8"))
        _CACHE[path] = p
    return _CACHE[path]


def all_pages() -> list[Path]:
    skip = ("_static", "_sources", "_downloads", "_images")
    return sorted(p for p in HTML.rglob("*.html")
                  if not p.relative_to(HTML).parts[0] in skip)


def source_docs() -> list[str]:
    """Docnames of the sources (hand-written, generated API, gallery)."""
    out = []
    for p in DOCS.rglob("*"):
        rel = p.relative_to(DOCS)
        if p.suffix not in (".rst", ".md") or rel.parts[0] in ("_build", "_ext",
                                                                "_intersphinx"):
            continue
        out.append(str(rel.with_suffix("")))
    return sorted(out)


def test_every_source_page_is_built_and_renders():
    missing, empty = [], []
    docs = source_docs()
    assert docs, f"no source pages under {DOCS}"
    for doc in docs:
        page = HTML / f"{doc}.html"
        if not page.is_file():
            missing.append(doc)
            continue
        p = parse(page)
        if p.h1 < 1 or p.text_len < 200:
            empty.append(doc)
    assert not missing, f"source pages without HTML: {missing}"
    assert not empty, f"pages without a title or body: {empty}"


def test_main_sections_are_in_the_index():
    index = parse(HTML / "index.html")
    targets = {urlsplit(h).path for h in index.hrefs}
    for doc in ("getting_started", "user_guide/index", "auto_examples/index", "theory",
                "reproducibility", "errata_index", "api", "benchmarks"):
        assert f"{doc}.html" in targets, doc


def test_no_broken_internal_links():
    broken = []
    pages = all_pages()
    assert pages, f"no built pages under {HTML}"
    for page in pages:
        p = parse(page)
        for ref in p.hrefs + p.imgs + p.scripts:
            parts = urlsplit(ref)
            if parts.scheme or ref.startswith(("//", "mailto:", "data:", "javascript:")):
                continue
            target = page if not parts.path else (page.parent / unquote(parts.path))
            target = Path(os.path.normpath(target))
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.relative_to(HTML)} -> {ref}")
                continue
            frag = unquote(parts.fragment)
            if frag and target.suffix == ".html" and frag not in parse(target).ids:
                broken.append(f"{page.relative_to(HTML)} -> {ref} (no anchor)")
    assert not broken, "broken links:\n" + "\n".join(broken[:50])


def test_gallery_examples_have_their_images():
    scripts = sorted((ROOT / "examples").glob("plot_*.py"))
    assert len(scripts) >= 6
    index = parse(HTML / "auto_examples" / "index.html")
    for script in scripts:
        name = script.stem
        page = HTML / "auto_examples" / f"{name}.html"
        assert page.is_file(), name
        imgs = [s for s in parse(page).imgs if f"sphx_glr_{name}_" in s]
        assert imgs, f"{name}: no figure on its page"
        for src in imgs:
            assert (page.parent / unquote(urlsplit(src).path)).is_file(), (name, src)
        assert any(f"{name}.html" in h for h in index.hrefs), f"{name} not in the gallery"
        assert any(f"sphx_glr_{name}_thumb" in s for s in index.imgs), f"{name}: thumbnail"


def test_formulas_are_rendered_with_mathjax():
    for doc in ("theory", "user_guide/roads", "api/ppfctl.blocks.ppf"):
        p = parse(HTML / f"{doc}.html")
        assert p.math >= 3, f"{doc}: no formulas"
        assert any("mathjax" in s.lower() for s in p.scripts), f"{doc}: MathJax not loaded"
    text = (HTML / "theory.html").read_text(encoding="utf-8")
    for eq in ("F_t = k_t(z_u - z_r)", r"\dot z_r(t) = -2\pi n_z V z_r(t)"):
        assert eq in text, eq


def test_theory_links_each_equation_to_its_function():
    hrefs = " ".join(parse(HTML / "theory.html").hrefs)
    for name in ("ppfctl.blocks.plant.plant_forces", "ppfctl.blocks.plant.plant_update",
                 "ppfctl.blocks.reference.reference_forces", "ppfctl.blocks.reference.reference_update",
                 "ppfctl.blocks.ppf.S", "ppfctl.blocks.ppf.transform", "ppfctl.blocks.ppf.normalized_error",
                 "ppfctl.blocks.controllers.proposed.proposed_law", "ppfctl.blocks.controllers.fac.fac_law",
                 "ppfctl.blocks.controllers.fac.fac_update", "ppfctl.blocks.roads.random_road_rate",
                 "ppfctl.blocks.roads.bump_road", "ppfctl.analysis.signals.rms"):
        assert f"#{name}" in hrefs, name


def test_api_documents_every_public_name():
    import ppfctl

    top = parse(HTML / "api" / "ppfctl.html")
    top_links = " ".join(top.hrefs)
    for n in ppfctl.__all__:
        obj = getattr(ppfctl, n)
        assert f"#{obj.__module__}.{n}" in top_links, n
    missing = []
    for m in pkgutil.walk_packages(ppfctl.__path__, "ppfctl."):
        if any(part.startswith("_") for part in m.name.split(".")):
            continue
        full = m.name
        page = HTML / "api" / f"{full}.html"
        if not page.is_file():
            missing.append(full)
            continue
        ids = parse(page).ids
        mod = importlib.import_module(full)
        missing += [f"{full}.{n}" for n in getattr(mod, "__all__", [])
                    if f"{full}.{n}" not in ids]
    assert not missing, f"not documented: {missing}"


def test_cli_reference_covers_the_parser():
    from ppfctl.cli.app import build_parser
    import argparse

    text = (HTML / "user_guide" / "cli.html").read_text(encoding="utf-8")
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        assert f'id="cli-{name}"' in text, name
        for action in p._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help"):
                    assert re.search(rf">{re.escape(flag)}\b", text), (name, flag)


def test_landing_page_numbers_are_those_of_the_pages_it_cites():
    """Each headline figure of docs/index.rst stands in a page that bullet cites."""
    text = (DOCS / "index.rst").read_text(encoding="utf-8")
    bullets = re.split(r"\n(?=\* )", text.split("What it finds", 1)[1].split(".. toctree::")[0])
    bullets = [b for b in bullets if b.startswith("* ")]
    assert len(bullets) >= 4, "the landing page lost its findings"
    stale = []
    for bullet in bullets:
        cited = re.findall(r":doc:`([^`<>]+)`", bullet)
        assert cited, f"a finding cites no page: {bullet[:60]}"
        sources = " ".join(next(DOCS.glob(f"{doc}.*")).read_text(encoding="utf-8")
                           for doc in cited)
        numbers = set(re.findall(r"(?<![\w.])\d+\.\d+|\d+(?= %)", bullet))
        stale += [(n, cited) for n in sorted(numbers)
                  if not re.search(rf"(?<![\d.]){re.escape(n)}(?![\d])", sources)]
    assert not stale, f"numbers on the landing page that its pages do not give: {stale}"
