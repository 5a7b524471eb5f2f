"""Fitted models as task-file text: each state's `ft:` entry, and the task file rewritten with
them and with the fit's command above `states:`."""

from __future__ import annotations

import pathlib
import re
import textwrap

import numpy as np

from .fitting import StateFit


def number_text(v, digits) -> str:
    """`v` with at most `digits` decimals, trailing zeros dropped ("-0" is "0")."""
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def ft_entry(fit: StateFit) -> str:
    """The state's `ft:` value as one flow-style YAML mapping (3 decimals for means and stds)."""
    mean = ", ".join(number_text(v, 2) for v in fit.mean)
    if np.count_nonzero(fit.covariance - np.diag(np.diag(fit.covariance))) == 0:
        diag = ", ".join(number_text(v, 4) for v in np.diag(fit.covariance))
        return f"{{mean: [{mean}], covariance_diagonal: [{diag}]}}"
    rows = ", ".join(
        "[" + ", ".join(number_text(v, 4) for v in row) + "]" for row in fit.covariance
    )
    return f"{{mean: [{mean}], covariance: [{rows}]}}"


_STATE_RE = re.compile(r"^(\s*)- name:\s*([A-Za-z0-9_]+)\s*$")
FIT_BLOCK = "# FT models fitted to recorded wrenches (each marked below with its samples), by"
FIT_MARK = "# fitted:"


def write_task_file(path, fits, command) -> str:
    """The task file's text with each fitted state's `ft:` entry (a one-line flow mapping or a
    block mapping under `ft:`) replaced by the fitted one, marked by a `# fitted:` line above
    it, and `command` in a comment block above `states:`. Marks and block of an earlier fit
    are replaced. The caller validates the result (load_task)."""
    lines = pathlib.Path(path).read_text().splitlines()
    # drop an earlier fit's block above `states:`
    cleaned, skipping = [], False
    for line in lines:
        if line.startswith(FIT_BLOCK):
            skipping = True
            continue
        if skipping and line.startswith("#   "):
            continue
        skipping = False
        cleaned.append(line)
    by_name = {f.name: f for f in fits}
    out, i, current, indent = [], 0, None, None
    while i < len(cleaned):
        line = cleaned[i]
        if line.startswith("states:"):
            out.append(FIT_BLOCK)
            out.extend("#   " + w for w in textwrap.wrap(command, 92, break_on_hyphens=False))
            out.append(line)
            i += 1
            continue
        m = _STATE_RE.match(line)
        if m:
            current, indent = m.group(2), len(m.group(1)) + 2
            out.append(line)
            i += 1
            continue
        key_indent = len(line) - len(line.lstrip(" "))
        if current in by_name and key_indent == indent and line.lstrip().startswith("ft:"):
            while out and out[-1].strip().startswith(FIT_MARK):
                out.pop()
            fit = by_name[current]
            out.append(
                f"{' ' * indent}{FIT_MARK} {fit.samples} samples; std "
                + " ".join(number_text(v, 3) for v in fit.std)
            )
            out.append(f"{' ' * indent}ft: {ft_entry(fit)}")
            i += 1
            # a block mapping: skip its deeper-indented lines
            while i < len(cleaned):
                nxt = cleaned[i]
                if not nxt.strip() or len(nxt) - len(nxt.lstrip(" ")) <= indent:
                    break
                i += 1
            current = None
            continue
        out.append(line)
        i += 1
    return "\n".join(out) + "\n"
