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


class Checker:
    """Typed, range-checked access to a nested mapping; every error names file, key and value."""

    def __init__(self, source, data, prefix=""):
        self.source = source
        self.data = data
        self.prefix = prefix
        self.used = set()

    def _key(self, key):
        return f"{self.prefix}{key}"

    def fail(self, key, value, why):
        raise ConfigError(f"{self.source}: key '{self._key(key)}' = {value!r}: {why}")

    def _get(self, key):
        if key not in self.data:
            raise ConfigError(f"{self.source}: key '{self._key(key)}' is missing")
        self.used.add(key)
        return self.data[key]

    def section(self, key):
        value = self._get(key)
        if not isinstance(value, dict):
            self.fail(key, value, "must be a mapping")
        return Checker(self.source, value, f"{self._key(key)}.")

    def number(self, key, lo=-math.inf, hi=math.inf, integer=False):
        value = self._get(key)
        ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
        if isinstance(value, bool) or not ok_type:
            self.fail(key, value, "must be an integer" if integer else "must be a number")
        if not math.isfinite(value) or not lo <= value <= hi:
            self.fail(key, value, f"must be in [{lo}, {hi}]")
        return int(value) if integer else float(value)

    def vector(self, key, length, lo=-math.inf, hi=math.inf):
        value = self._get(key)
        if not isinstance(value, list) or len(value) != length:
            self.fail(key, value, f"must be a list of {length} numbers")
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                self.fail(key, value, "must contain only finite numbers")
            if not lo <= v <= hi:
                self.fail(key, value, f"elements must be in [{lo}, {hi}]")
        return [float(v) for v in value]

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
