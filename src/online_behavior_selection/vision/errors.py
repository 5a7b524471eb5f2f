"""Errors of the vision package; each message is one line naming the file, key, topic or class."""

from ..common.config_check import Checker, ConfigError


class VisionError(Exception):
    """Base class: bad input that stops a tool or node with a one-line message."""


class VisionParamError(VisionError, ConfigError):
    """A parameter (from a file or the parameter server) has a bad value. A ConfigError, so
    whoever stops on a bad configuration file stops on a vision one alike."""


class VisionDataError(VisionError):
    """A bag, image, histogram or goal-view file cannot be used."""


class UnreachableViewError(VisionError):
    """A renderer cannot show the requested camera pose (e.g. the simulated arm cannot reach
    it); the recorder skips the pose and draws the set's next one."""


class VisionChecker(Checker):
    """common.config_check's Checker raising VisionParamError: one line naming the file (or
    node), the key and the value."""

    error = VisionParamError
