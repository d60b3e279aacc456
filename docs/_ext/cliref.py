"""``.. ppfctl-cli::`` -- the command-line reference, generated from the parser.

The directive imports :func:`ppfctl.cli.app.build_parser` at build time and renders
the program and each subcommand: description, usage line and one entry per
argument (flags, metavar, choices, default, help). Nothing is typed by hand, so
the page cannot drift from ``ppfctl --help``.

Options: ``:command: NAME`` renders one subcommand only.
"""
from __future__ import annotations

import argparse
import re

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles


def _subparsers(parser: argparse.ArgumentParser) -> dict:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            return {name: (sub, helps.get(name, "")) for name, sub in action.choices.items()}
    return {}


def _usage(parser: argparse.ArgumentParser) -> str:
    text = parser.format_usage().strip()
    return text[len("usage: "):] if text.startswith("usage: ") else text


def _rst_escape(text: str) -> str:
    """Help text as reST: markup characters escaped, flags as literals."""
    text = text.replace("\\", "\\\\").replace("*", "\\*").replace("`", "\\`") \
        .replace("|", "\\|")
    # ``--speed`` stays two hyphens (no smart dash) and reads as a flag
    return re.sub(r"(?<![\w-])(--?[A-Za-z][\w-]*)", r"``\1``", text)


def _argument_lines(parser: argparse.ArgumentParser, action: argparse.Action) -> list[str]:
    fmt = parser._get_formatter()
    # as ``--help`` writes it: "--road {random,bump,sine,file}", "--speed KMH"
    name = fmt._format_action_invocation(action)
    lines = [f"``{name}``"]
    body = []
    if action.help and action.help is not argparse.SUPPRESS:
        body.append(_rst_escape(fmt._expand_help(action)))
    if action.choices and not isinstance(action, argparse._SubParsersAction):
        body.append("Choices: " + ", ".join(f"``{c}``" for c in action.choices) + ".")
    if action.required:
        body.append("Required.")
    if action.option_strings and action.nargs != 0 and action.default not in (
            None, [], argparse.SUPPRESS):
        body.append(f"Default: ``{action.default}``.")
    if isinstance(action, argparse._AppendAction):
        body.append("Repeatable.")
    lines += ["   " + (" ".join(body) if body else "(no description)"), ""]
    return lines


def _parser_lines(parser: argparse.ArgumentParser, title: str, char: str,
                  description: str = "") -> list[str]:
    lines = [title, char * len(title), ""]
    desc = description or parser.description or ""
    if desc:
        lines += [_rst_escape(desc[0].upper() + desc[1:]) + ("" if desc.endswith(".") else "."), ""]
    lines += [".. code-block:: text", "", "   " + _usage(parser).replace("\n", "\n   "), ""]
    args = [a for a in parser._actions
            if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]
    if args:
        for a in args:
            lines += _argument_lines(parser, a)
        lines.append("")
    return lines


class PpfctlCli(SphinxDirective):
    """Render ``ppfctl.cli.app.build_parser()``."""

    has_content = False
    option_spec = {"command": directives.unchanged}

    def run(self):
        from ppfctl.cli.app import build_parser

        parser = build_parser()
        subs = _subparsers(parser)
        only = self.options.get("command")
        lines: list[str] = []
        if only is None:
            lines += [".. code-block:: text", "",
                      "   " + _usage(parser).replace("\n", "\n   "), ""]
            lines += [_rst_escape(parser.description or ""), ""]
            lines += ["Subcommands:", ""]
            for name, (_, help_) in subs.items():
                lines += [f"* :ref:`ppfctl {name} <cli-{name}>` -- {_rst_escape(help_)}"]
            lines.append("")
        for name, (sub, help_) in subs.items():
            if only is not None and name != only:
                continue
            lines += [f".. _cli-{name}:", ""]
            lines += _parser_lines(sub, f"ppfctl {name}", "-", help_)
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source="<ppfctl-cli>"), node)
        return node.children


def setup(app):
    app.add_directive("ppfctl-cli", PpfctlCli)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
