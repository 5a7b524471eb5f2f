"""Errors of the vision package; each message is one line naming the file, key, topic or class."""

from ..common.config_check import ConfigError


class VisionError(Exception):
    """Base class: bad input that stops a tool or node with a one-line message."""


class VisionParamError(VisionError, ConfigError):
    """A parameter (from a file or the parameter server) has a bad value. A ConfigError, so
    whoever stops on a bad configuration file stops on a vision one alike."""


class VisionDataError(VisionError):
    """A bag, image, histogram or goal-view file cannot be used."""


def require(condition: bool, source: str, key: str, value, what: str) -> None:
    """Raise VisionParamError('<source>: <key>=<value>: <what>') unless condition holds."""
    if not condition:
        raise VisionParamError(f"{source}: {key}={value!r}: {what}")
