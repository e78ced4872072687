"""Exceptions raised by the core package."""

from __future__ import annotations

__all__ = ["TransitionDetectorError", "ConfigError", "RecordingError"]


class TransitionDetectorError(Exception):
    """Base of every error this package raises on purpose."""


class ConfigError(TransitionDetectorError, ValueError):
    """A configuration value is missing, of the wrong type or out of range.

    The message names the offending key and the allowed range.
    """


class RecordingError(TransitionDetectorError, ValueError):
    """A recording file is malformed; the message names file, line and column."""
