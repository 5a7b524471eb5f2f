#!/usr/bin/env python3
"""The controller nodelet's parameters from their one declaration, cfg/controller_parameters.yaml.

  controller_parameters.py header OUT     write the C++ header (CMake runs it at build time)
  controller_parameters.py page [--write] print (or write into doc/nodes/controller.md) the
                                          page's Parameters section; --check: fail if it differs

cfg/Controller.cfg and the tests import load() from here. Plain Python and PyYAML, no ROS.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import re
import sys

import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]
DECLARATION = REPO / "cfg" / "controller_parameters.yaml"
PAGE = REPO / "doc" / "nodes" / "controller.md"
TYPES = re.compile(r"bool|int|double|string|double\[(\d*)\]")
BOUND = re.compile(r"-?(?:\d+(?:\.\d*)?(?:e-?\d+)?|inf)|[a-z_][\w/]*")


@dataclasses.dataclass(frozen=True)
class Bound:
    value: float | None  # a number, or None when `key` is another parameter
    key: str | None
    inclusive: bool

    def text(self) -> str:
        return self.key if self.key else f"{self.value:g}"


@dataclasses.dataclass(frozen=True)
class Param:
    key: str
    type: str
    doc: str
    struct: str  # node | core
    default: object = None
    range: str | None = None
    low: Bound | None = None
    high: Bound | None = None
    choices: tuple = ()
    field: str | None = None
    note: str | None = None
    shipped: object = None
    checked: str | None = None
    live: dict | None = None
    private: bool = True
    read: bool = True

    @property
    def size(self) -> int | None:
        """Element count: None for a scalar, 0 for a list of any length."""
        m = TYPES.fullmatch(self.type)
        return None if m.group(1) is None else int(m.group(1) or 0)

    @property
    def identifier(self) -> str:
        return self.key.replace("/", "_")

    def live_names(self) -> list[str]:
        if not self.live:
            return []
        elements = self.live.get("elements")
        return [f"{self.identifier}_{e}" for e in elements] if elements else [self.identifier]

    def shipped_value(self):
        """config/controller.yaml's value as declared (the default unless `shipped:` says)."""
        return self.default if self.shipped is None else self.shipped


@dataclasses.dataclass(frozen=True)
class Group:
    title: str
    struct: str
    parameters: tuple


def parse_range(text: str) -> tuple[Bound | None, Bound | None]:
    """'> 0', '>= key', '< 1', '(0, 2000]', '[0, rate]' -> (low, high)."""
    m = re.fullmatch(r"(>=|>|<=|<)\s*(\S+)", text)
    if m:
        op, value = m.groups()
        bound = _bound(value, "=" in op)
        return (bound, None) if op.startswith(">") else (None, bound)
    m = re.fullmatch(r"([(\[])\s*([^,]+?)\s*,\s*([^)\]]+?)\s*([)\]])", text)
    if not m:
        raise ValueError(f"range {text!r}: not '> a', '>= a', '(a, b]', ...")
    return _bound(m.group(2), m.group(1) == "["), _bound(m.group(3), m.group(4) == "]")


def _bound(text: str, inclusive: bool) -> Bound:
    if not BOUND.fullmatch(text):
        raise ValueError(f"range bound {text!r}: not a number or a parameter key")
    try:
        return Bound(float(text), None, inclusive)
    except ValueError:
        return Bound(None, text, inclusive)


def load(path: pathlib.Path = DECLARATION) -> list[Group]:
    """The declaration's groups; a bad entry raises ValueError, one line naming the file."""
    try:
        return _load(yaml.safe_load(path.read_text()))
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if isinstance(exc, KeyError):
            why = f"missing key {exc}"
        raise ValueError(f"{path}: {why}") from None


def _load(data) -> list[Group]:
    groups, keys = [], {}
    for g in data["groups"]:
        params = []
        for entry in g["parameters"]:
            entry = dict(entry)
            unknown = set(entry) - {f.name for f in dataclasses.fields(Param)}
            if unknown:
                raise ValueError(f"{entry.get('key')}: unknown fields {sorted(unknown)}")
            if "range" in entry:
                entry["low"], entry["high"] = parse_range(entry["range"])
            entry["choices"] = tuple(entry.get("choices", ()))
            key_prefix, field_prefix = g.get("key_prefix", ""), g.get("field_prefix", "")
            if "field" not in entry and entry.get("read", True):
                if not entry["key"].startswith(key_prefix):
                    raise ValueError(f"{entry['key']}: not under {key_prefix} (give its field)")
                rest = entry["key"][len(key_prefix) :]
                entry["field"] = field_prefix + rest.replace("/", "_")
            p = Param(struct=g["struct"], **entry)
            _check(p, keys)
            keys[p.key] = p
            params.append(p)
        groups.append(Group(g["title"], g["struct"], tuple(params)))
    for p in keys.values():
        for b in (p.low, p.high):
            if b and b.key and (b.key not in keys or keys[b.key].struct != p.struct):
                raise ValueError(f"{p.key}: bound {b.key} is not a parameter of its struct")
        if p.live and p.live["group"] not in data["live_groups"]:
            raise ValueError(f"{p.key}: live group {p.live['group']} not in live_groups")
    return groups


def _check(p: Param, seen: dict) -> None:
    if p.key in seen:
        raise ValueError(f"{p.key} declared twice")
    if not TYPES.fullmatch(p.type):
        raise ValueError(f"{p.key}: type {p.type}")
    if p.read and (p.field is None or "default" not in _given(p)):
        raise ValueError(f"{p.key}: a parameter the nodelet reads needs a field and a default")
    if p.read and not _of_type(p.default, p.type):
        raise ValueError(f"{p.key}: default {p.default!r} is not a {p.type}")
    if any(q.identifier == p.identifier for q in seen.values()):
        raise ValueError(f"{p.key}: its C++ name {p.identifier} is taken")


def _given(p: Param) -> set:
    return {f.name for f in dataclasses.fields(p) if getattr(p, f.name) is not None}


def _of_type(value, type_: str) -> bool:
    m = TYPES.fullmatch(type_)
    if m.group(1) is not None:
        size = int(m.group(1) or 0)
        return (
            isinstance(value, list)
            and (not size or len(value) == size)
            and all(_of_type(v, "double") for v in value)
        )
    if type_ == "bool":
        return isinstance(value, bool)
    if type_ == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if type_ == "double":
        return isinstance(value, int | float) and not isinstance(value, bool)
    return isinstance(value, str)


def live_groups(path: pathlib.Path = DECLARATION) -> list[str]:
    return list(yaml.safe_load(path.read_text())["live_groups"])


def parameters(groups: list[Group] | None = None) -> list[Param]:
    return [p for g in groups or load() for p in g.parameters]


def within(p: Param, value, bound_value=lambda key: None) -> bool:
    """Whether a value (each element of a list) is in p's declared range; a bound naming another
    parameter takes bound_value(key). NaN and +-inf are outside any range."""
    values = value if isinstance(value, list) else [value]
    for v in values:
        if (p.low or p.high) and not math.isfinite(v):
            return False
        for bound, sign in ((p.low, 1), (p.high, -1)):
            if bound:
                b = bound.value if bound.key is None else bound_value(bound.key)
                if not (sign * (v - b) > 0 or (bound.inclusive and v == b)):
                    return False
    return not p.choices or value in p.choices


# --- output ------------------------------------------------------------------------------------
def fmt(value) -> str:
    """A value as the page and the C++ messages write it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, str):
        return value if value else '""'
    return repr(value)


def range_text(p: Param, ascii_ops: bool = False) -> str:
    """The page's (or a C++ message's, ascii_ops) range: '> 0', '≥ x', 'range (0, 1]'."""
    ge = ">=" if ascii_ops else "≥"
    if p.low and p.high:
        lo = "[" if p.low.inclusive else "("
        hi = "]" if p.high.inclusive else ")"
        text = f"{lo}{p.low.text()}, {p.high.text()}{hi}"
        return ("must be in " if ascii_ops else "range ") + text
    le = "<=" if ascii_ops else "≤"
    if p.low:
        text = f"{ge if p.low.inclusive else '>'} {p.low.text()}"
    else:
        text = f"{le if p.high.inclusive else '<'} {p.high.text()}"
    return ("must be " if ascii_ops else "each " if p.size is not None else "") + text


def page_entry(p: Param) -> str:
    name = f"~{p.key}" if p.private else p.key
    parts = [p.type]
    if p.read:
        default = f"default `{fmt(p.default)}`"
        if p.note:
            default += f" ({p.note})"
        if p.shipped is not None:
            default += f"; controller.yaml: `{fmt(p.shipped)}`"
        parts.append(default)
    else:
        parts += ["default none", "required"]
    if p.range:
        parts.append(range_text(p))
    if p.choices:
        parts.append("one of " + ", ".join(f"`{c}`" for c in p.choices))
    return f"- `{name}` ({', '.join(parts)}) — {p.doc}"


PAGE_INTRO = """\
Private parameters, declared in `cfg/controller_parameters.yaml` (this list is generated from it:
`tools/controller_parameters.py page --write`); the defaults are those built in
(`config/controller.yaml` lists the shipped values; where they differ, both are given). Units:
m, rad, s, N."""


def page_section(groups: list[Group] | None = None) -> str:
    out = [PAGE_INTRO]
    for g in groups or load():
        out += ["", g.title, ""] + [page_entry(p) for p in g.parameters]
    return "\n".join(out) + "\n"


def write_page(text: str, page: pathlib.Path = PAGE) -> str:
    """The page with its Parameters section replaced by text."""
    head, rest = page.read_text().split("\n## Parameters\n\n", 1)
    tail = rest.split("\n## ", 1)[1]
    return f"{head}\n## Parameters\n\n{text}\n## {tail}"


def cpp_value(p: Param, value) -> str:
    if isinstance(value, list):
        return "{" + ", ".join(cpp_value(p, float(v)) for v in value) + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float) and math.isinf(value):
        return ("" if value > 0 else "-") + "std::numeric_limits<double>::infinity()"
    if p.type == "int":
        return str(value)
    return repr(float(value))


def _cpp_default(p: Param) -> str:
    name = p.identifier
    if p.size == 0:
        return f"inline const std::vector<double> {name} = {cpp_value(p, p.default)};"
    if p.size:
        return f"constexpr std::array<double, {p.size}> {name} = {{{cpp_value(p, p.default)}}};"
    ctype = {"bool": "bool", "int": "int", "double": "double", "string": "char"}[p.type]
    if p.type == "string":
        return f"constexpr const {ctype}* {name} = {cpp_value(p, p.default)};"
    return f"constexpr {ctype} {name} = {cpp_value(p, p.default)};"


def _cpp_check(p: Param, by_key: dict) -> list[str]:
    """The statements of p's range check in checkRanges (the struct is `c`)."""
    if not (p.range or p.choices) or p.checked:
        return []
    field = f"c.{p.field}"
    if p.choices:
        allowed = " && ".join(f"{field} != {cpp_value(p, c)}" for c in p.choices)
        said = " or ".join(f"'{c}'" for c in p.choices)
        return [f'if ({allowed}) return "{p.key} = \'" + {field} + "\': must be {said}";']
    conditions, said = [], range_text(p, ascii_ops=True)
    tail = ""
    for bound, op in ((p.low, ">"), (p.high, "<")):
        if not bound:
            continue
        value = cpp_value(p, bound.value) if bound.key is None else f"c.{by_key[bound.key].field}"
        if bound.key is not None:
            tail = f' + " (" + num({value}) + ")"'
        conditions.append(f"v {op}{'=' if bound.inclusive else ''} {value}")
    finite = "" if p.type == "int" else "std::isfinite(v) && "
    test = f"!({finite}{' && '.join(conditions)})"
    message = f'"{{key}} = " + num(v) + ": {said}"{tail}'
    if p.size is None:
        return [
            f"if (const auto v = {field}; {test})",
            f"  return {message.replace('{key}', p.key)};",
        ]
    key = p.key + '[" + std::to_string(i) + "]'
    return [
        f"for (int i = 0; i < static_cast<int>({field}.size()); ++i)",
        f"  if (const double v = {field}[i]; {test}) return {message.replace('{key}', key)};",
    ]


def cpp_header(groups: list[Group] | None = None) -> str:
    groups = groups or load()
    params = [p for g in groups for p in g.parameters if p.read]
    by_key = {p.key: p for p in params}
    out = [
        "// Generated from cfg/controller_parameters.yaml by tools/controller_parameters.py: edit",
        "// the declaration, not this file. The controller's start-up parameters: built-in",
        "// defaults, the list the nodelet reads, and the declared range checks. No ROS.",
        "#pragma once",
        "",
        "#include <array>",
        "#include <cmath>",
        "#include <cstddef>",
        "#include <limits>",
        "#include <sstream>",
        "#include <string>",
        "#include <vector>",
        "",
        "namespace obs_controllers {",
        "namespace parameters {",
        "",
        "// The built-in default of each parameter (key with '/' as '_').",
        "namespace defaults {",
    ]
    out += [_cpp_default(p) for p in params]
    out += [
        "}  // namespace defaults",
        "",
        "inline std::string num(double v) {",
        "  std::ostringstream s;",
        "  s << v;",
        "  return s.str();",
        "}",
        "inline std::string num(int v) { return std::to_string(v); }",
    ]
    for struct, what in (
        ("node", "the nodelet's own config (NodeConfig)"),
        ("core", "the core's (CoreParams)"),
    ):
        mine = [p for p in params if p.struct == struct]
        name = struct.capitalize()
        out += [
            "",
            f"// f(key, member) for every parameter of {what}, in declaration order.",
            "template <class Config, class F>",
            f"void forEach{name}Parameter(Config& c, F&& f) {{",
        ]
        out += [f'  f("{p.key}", c.{p.field});' for p in mine]
        out += [
            "}",
            "",
            f"// Empty if every declared range of {what} holds; else",
            '// "<key> = <value>: <why>" for the first that does not (in declaration order).',
            "// NaN and +-inf are out of every range.",
            "template <class Config>",
            f"std::string check{name}Ranges(const Config& c) {{",
        ]
        out += ["  " + line for p in mine for line in _cpp_check(p, by_key)]
        out += ['  return "";', "}"]
    out += ["", "}  // namespace parameters", "}  // namespace obs_controllers", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    header = sub.add_parser("header", help="write the C++ header")
    header.add_argument("out", type=pathlib.Path)
    page = sub.add_parser("page", help="the Parameters section of doc/nodes/controller.md")
    page.add_argument("--write", action="store_true", help="write it into the page")
    page.add_argument("--check", action="store_true", help="fail if the page differs")
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except ValueError as exc:  # a bad declaration: one line, no traceback in the build log
        print(f"controller_parameters: {exc}", file=sys.stderr)
        return 2


def _run(args) -> int:
    if args.command == "header":
        text = cpp_header()
        if not args.out.exists() or args.out.read_text() != text:  # no rebuild when unchanged
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(text)
        return 0
    text = page_section()
    if args.write:
        PAGE.write_text(write_page(text))
    elif args.check:
        if write_page(text) != PAGE.read_text():
            print(f"{PAGE}: Parameters section differs; run {sys.argv[0]} page --write")
            return 1
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
