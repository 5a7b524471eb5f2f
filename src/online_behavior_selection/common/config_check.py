"""Loading and checking the package's YAML configuration files, one checker for all of them.

A bad file stops its reader with one line naming the file, the key and the value (ConfigError).
"""

import math
import pathlib

import yaml


class ConfigError(ValueError):
    """A configuration file (or parameter) is malformed; the one-line message names the file and
    the key, and the value when there is one."""


def load_yaml(path):
    """Read a YAML mapping; errors name the file."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc.__class__.__name__})") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def shown(value, limit=80):
    """A value as an error line shows it: repr, cut to `limit` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Checker:
    """Typed, range-checked access to a nested mapping; every error names file, key and value.

    The value-level checks (`check_*`, `mapping`) also serve files whose structure is not a
    mapping all the way down (a task file's list of states): they take the key and the value.
    Errors are of type `error`, a ConfigError subclass, so a file's reader may name its own
    kind: given to the constructor, or a subclass's class attribute.
    """

    error = ConfigError

    def __init__(self, source, data, prefix="", error=None):
        self.source = str(source)
        self.data = data
        self.prefix = prefix
        self.used = set()
        if error is not None:
            self.error = error

    def _key(self, key):
        return f"{self.prefix}{key}"

    def fail(self, key, value, why):
        raise self.error(f"{self.source}: key '{self._key(key)}' = {shown(value)}: {why}")

    def missing(self, key):
        raise self.error(f"{self.source}: key '{self._key(key)}' is missing")

    def _get(self, key):
        if key not in self.data:
            self.missing(key)
        self.used.add(key)
        return self.data[key]

    def section(self, key):
        value = self._get(key)
        if not isinstance(value, dict):
            self.fail(key, value, "must be a mapping")
        return type(self)(self.source, value, f"{self._key(key)}.", self.error)

    # --- value-level checks: key names the value in the error, value is checked as given
    def check_number(self, key, value, lo=-math.inf, hi=math.inf, integer=False):
        ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
        if isinstance(value, bool) or not ok_type:
            self.fail(key, value, "must be an integer" if integer else "must be a number")
        if not math.isfinite(value) or not lo <= value <= hi:
            self.fail(key, value, f"must be in [{lo}, {hi}]")
        return int(value) if integer else float(value)

    def check_vector(self, key, value, length, lo=-math.inf, hi=math.inf):
        if not isinstance(value, list | tuple) or len(value) != length:
            self.fail(key, value, f"must be a list of {length} numbers")
        return [self.check_number(f"{key}[{i}]", v, lo, hi) for i, v in enumerate(value)]

    def check_name(self, key, value):
        if not isinstance(value, str) or not value or not value.replace("_", "").isalnum():
            self.fail(key, value, "must be a non-empty name of letters, digits and '_'")
        return value

    def mapping(self, key, value, allowed, required=()):
        """`value` must be a mapping with keys from `allowed`, every one of `required` present;
        its keys are named `key.k` (just `k` for key '')."""
        if not isinstance(value, dict):
            self.fail(key, value, "must be a mapping")

        def inner(k):
            return f"{key}.{k}" if key else k

        for k in value:
            if k not in allowed:
                self.fail(inner(k), value[k], f"unknown key; allowed: {sorted(allowed)}")
        for k in sorted(required):
            if k not in value:
                self.missing(inner(k))
        return value

    # --- keys of this checker's mapping
    def number(self, key, lo=-math.inf, hi=math.inf, integer=False):
        return self.check_number(key, self._get(key), lo, hi, integer)

    def vector(self, key, length, lo=-math.inf, hi=math.inf):
        return self.check_vector(key, self._get(key), length, lo, hi)

    def choice(self, key, options):
        value = self._get(key)
        if value not in options:
            self.fail(key, value, f"must be one of {sorted(options)}")
        return value

    def flag(self, key):
        value = self._get(key)
        if not isinstance(value, bool):
            self.fail(key, value, "must be true or false")
        return value

    def finish(self):
        """Refuse keys nobody read (typos would otherwise be silently ignored)."""
        for key in self.data:
            if key not in self.used:
                self.fail(key, self.data[key], "unknown key")
