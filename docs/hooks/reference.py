"""MkDocs hook: the CLI and HTTP references, generated from the code at build time so they cannot drift.

A page that holds the marker ``<!-- loopkin:cli -->`` gets every ``loopkin`` subcommand with its usage and options,
rendered from the argparse parser (:func:`loopkin.cli.build_parser`); ``<!-- loopkin:http -->`` gets every route of
the service with its request fields and answers, rendered from ``create_app().openapi()``. The marker is replaced
in the page's Markdown before MkDocs renders it, so the headings are anchors like any other (``#loopkin-solve``,
``#post-solve``) and a broken link to them fails the strict build.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from typing import Any

CLI_MARKER = "<!-- loopkin:cli -->"
HTTP_MARKER = "<!-- loopkin:http -->"


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace the markers with the generated references (MkDocs calls this for every page)."""
    if CLI_MARKER in markdown:
        markdown = markdown.replace(CLI_MARKER, cli_reference())
    if HTTP_MARKER in markdown:
        markdown = markdown.replace(HTTP_MARKER, http_reference())
    return markdown


# ---------------------------------------------------------------------------------------------------------------
# The CLI, from argparse.


def _cell(text: object) -> str:
    """Text for one Markdown table cell: one line, pipes escaped, backquotes kept."""
    return " ".join(str(text).split()).replace("|", "\\|").replace("[", "\\[")


def _subcommands(parser: argparse.ArgumentParser, prefix: str) -> Iterator[tuple[str, argparse.ArgumentParser]]:
    """Every subcommand under ``parser`` (depth first, in the parser's order), with its full name."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help for choice in action._choices_actions}
            for name, sub in action.choices.items():
                full = f"{prefix} {name}"
                sub.description = sub.description or helps.get(name)
                yield full, sub
                yield from _subcommands(sub, full)


def _option_row(action: argparse.Action) -> str | None:
    if action.help == argparse.SUPPRESS or isinstance(action, argparse._SubParsersAction):
        return None
    if action.option_strings:
        names = ", ".join(f"`{name}`" for name in action.option_strings)
    else:
        names = f"`{action.metavar or action.dest}`"
    if action.nargs == 0:
        value = ""
    elif action.choices is not None:
        value = " \\| ".join(f"`{choice}`" for choice in action.choices)
    else:
        metavar = action.metavar if isinstance(action.metavar, str) else action.dest.upper()
        value = f"`{metavar}`"
    default = ""
    if action.nargs != 0 and action.default not in (None, argparse.SUPPRESS) and action.option_strings:
        default = f"`{action.default}`"
    text = (action.help or "") % {"default": action.default, "prog": "", "dest": action.dest}
    return f"| {names} | {value} | {default} | {_cell(text)} |"


def _command_section(name: str, parser: argparse.ArgumentParser) -> list[str]:
    usage = parser.format_usage().removeprefix("usage: ").strip()
    lines = [f"## {name}", ""]
    if parser.description:
        lines += [_cell(parser.description), ""]
    lines += ["```text", usage, "```", ""]
    for group in parser._action_groups:
        rows = [row for row in map(_option_row, group._group_actions) if row is not None]
        if not rows:
            continue
        lines += [f"**{group.title}**" + (f": {_cell(group.description)}" if group.description else ""), ""]
        lines += ["| option | value | default | meaning |", "|---|---|---|---|", *rows, ""]
    return lines


def cli_reference() -> str:
    """Markdown for every ``loopkin`` subcommand: usage, then one table of options per argument group."""
    from loopkin.cli import build_parser

    root = build_parser()
    lines = ["```text", root.format_usage().removeprefix("usage: ").strip(), "```", ""]
    if root.description:
        lines += [_cell(root.description), ""]
    for name, sub in _subcommands(root, "loopkin"):
        lines += _command_section(name, sub)
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------------
# The HTTP API, from the OpenAPI schema.


def _type(schema: dict[str, Any]) -> str:
    if "$ref" in schema:
        return schema["$ref"].rsplit("/", 1)[1]
    if "anyOf" in schema:
        return " or ".join(_type(option) for option in schema["anyOf"])
    if "enum" in schema:
        return " \\| ".join(json.dumps(value) for value in schema["enum"])
    kind = schema.get("type", "any")
    if kind == "array" and "items" in schema:
        return f"array of {_type(schema['items'])}"
    if kind == "object" and isinstance(schema.get("additionalProperties"), dict):
        return f"object of {_type(schema['additionalProperties'])}"
    return str(kind)


def _fields(schema: dict[str, Any]) -> list[str]:
    required = set(schema.get("required", ()))
    rows = ["| field | type | default | meaning |", "|---|---|---|---|"]
    for name, field in schema.get("properties", {}).items():
        default = "required" if name in required else ""
        if "default" in field:
            default = f"`{json.dumps(field['default'])}`"
        rows.append(f"| `{name}` | {_cell(_type(field))} | {_cell(default)} | {_cell(field.get('description', ''))} |")
    return rows


def http_reference() -> str:
    """Markdown for every route of ``loopkin serve``: summary, request fields, status codes and what they carry."""
    from loopkin.service.app import create_app

    spec = create_app().openapi()
    schemas = spec.get("components", {}).get("schemas", {})
    lines = [f"Generated from the service's OpenAPI schema ({spec['info']['title']} {spec['info']['version']}).", ""]
    used: list[str] = []
    for path, methods in spec["paths"].items():
        for method, operation in methods.items():
            lines += [f"## {method.upper()} {path}", ""]
            if operation.get("description"):
                lines += [_cell(operation["description"].replace("``", "`")), ""]
            for parameter in operation.get("parameters", ()):
                where, name = parameter["in"], parameter["name"]
                what = parameter.get("description") or _type(parameter.get("schema", {}))
                lines += [f"- {where} parameter `{name}`: {_cell(what)}", ""]
            body = operation.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema")
            if body is not None:
                name = _type(body)
                lines += ["", f"Request body: `{name}` (JSON)", "", *_fields(schemas.get(name, body)), ""]
            lines += ["| status | content | answer |", "|---|---|---|"]
            for status, response in operation.get("responses", {}).items():
                content = response.get("content", {})
                kinds = []
                for kind, value in content.items():
                    schema = value.get("schema")
                    kinds.append(f"`{kind}`" + (f" ({_type(schema)})" if schema else ""))
                    if schema and "$ref" in schema and _type(schema) not in used:
                        used.append(_type(schema))
                lines.append(f"| {status} | {_cell(', '.join(kinds))} | {_cell(response.get('description', ''))} |")
            lines.append("")
    lines += ["## Schemas", ""]
    for name in used:
        lines += [f"### {name}", "", _cell(schemas[name].get("description", "")), "", *_fields(schemas[name]), ""]
    return "\n".join(lines)
