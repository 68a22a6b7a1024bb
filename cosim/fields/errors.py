"""The one error type of the fields package."""

from __future__ import annotations


class FieldError(ValueError):
    """Bad field input: the message names the file, key or value and what was expected.

    For schema errors ``path`` is the key path in the field's data (e.g.
    ``("workspace", "obstacles", 0, "radius")``) and ``line`` its line in the file, if known.
    """

    def __init__(self, message: str, path: tuple = (), line: int | None = None) -> None:
        super().__init__(message)
        self.path, self.line = tuple(path), line


class FieldWarning(UserWarning):
    """A field was computed but is degraded (the message says where and what to change)."""
