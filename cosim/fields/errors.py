"""The one error type of the fields package."""

from __future__ import annotations


class FieldError(ValueError):
    """Bad field input: the message names the file, key or value and what was expected."""


class FieldWarning(UserWarning):
    """A field was computed but is degraded (the message says where and what to change)."""
