"""Progress bars and log output, on stderr only (stdout keeps the checks table and reports).

Library code shows long work with :func:`bar` (a tqdm bar over a known total) or
:func:`working` (an elapsed-time line for work without a count, shown only when it lasts
longer than ``delay``), and reports through ``logging.getLogger(__name__)`` — never
``print``. Whether bars show:

1. :func:`set_progress` (the CLI's ``--progress`` / ``--no-progress``) when it was given;
2. else the caller's own choice (``Settings.progress``, a study's ``simulation.progress``);
3. else on exactly when stderr is a terminal.

The CLI calls :func:`configure_logging` (``--quiet`` / ``--verbose``) and
:func:`show_warnings_once` (a warning is printed once, as ``warning: <message>``).
"""

from __future__ import annotations

import contextlib
import logging
import sys
import threading
import time
import warnings
from typing import Any, Iterator

from tqdm import tqdm

_choice: bool | None = None
DELAY = 0.5  # seconds before a bar appears (short work shows none)
WORKING_DELAY = 2.0  # seconds before work without a count (a field solve) shows its elapsed time
_cli_verbosity: list[int | None] = [None]  # the running CLI command's -q/-v level (None: not in the CLI)
_open_line = [False]  # a :func:`working` line is on stderr without its newline yet


def set_progress(on: bool | None) -> None:
    """Force progress bars on (True) or off (False) for this process; None: automatic."""
    global _choice
    _choice = on


def progress_on(requested: bool | None = None) -> bool:
    """Whether to show progress: the process-wide choice, else ``requested``, else a terminal on stderr."""
    if _choice is not None:
        return _choice
    if requested is not None:
        return requested
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def bar(total: float | None = None, desc: str = "", unit: str = "it", requested: bool | None = None,
        delay: float | None = None, **kwargs: Any) -> tqdm:
    """A tqdm bar on stderr, disabled unless :func:`progress_on`; shown after ``delay`` (default
    :data:`DELAY`) seconds."""
    return tqdm(total=total, desc=desc, unit=unit, disable=not progress_on(requested),
                delay=DELAY if delay is None else delay,
                file=sys.stderr, dynamic_ncols=True, leave=False, **kwargs)


@contextlib.contextmanager
def working(desc: str, requested: bool | None = None, delay: float | None = None) -> Iterator[None]:
    """Show ``desc`` with the elapsed time while the block runs, if it runs longer than ``delay``
    (default :data:`WORKING_DELAY`) seconds."""
    delay = WORKING_DELAY if delay is None else delay
    if not progress_on(requested):
        yield
        return
    done = threading.Event()
    t0 = time.perf_counter()

    def tick() -> None:
        if done.wait(delay):
            return
        while not done.is_set():
            sys.stderr.write(f"\r{desc} ({time.perf_counter() - t0:.0f} s)")
            sys.stderr.flush()
            _open_line[0] = True
            done.wait(0.5)
        sys.stderr.write(f"\r{desc} ({time.perf_counter() - t0:.1f} s)\n")
        sys.stderr.flush()
        _open_line[0] = False

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def notice(message: str, requested: bool | None = None) -> None:
    """Say ``message`` on stderr, on its own line: a pause about to happen that has no count, such as
    the first run's kernel compile. In a CLI command always (silent under ``--quiet``); from Python
    when progress shows."""
    shown = _cli_verbosity[0] >= 0 if _cli_verbosity[0] is not None else progress_on(requested)
    if shown:
        if _open_line[0]:
            sys.stderr.write("\n")
            _open_line[0] = False
        tqdm.write(message, file=sys.stderr)


class _Words(logging.Handler):
    """``warning: message`` (``error:``, ``info:``, ``debug:``) on stderr, the CLI's one-line form,
    on its own line beside progress bars and :func:`working` lines."""

    def emit(self, record: logging.LogRecord) -> None:
        if _open_line[0]:
            sys.stderr.write("\n")
            _open_line[0] = False
        tqdm.write(f"{record.levelname.lower()}: {record.getMessage()}", file=sys.stderr)


def configure_logging(verbosity: int = 0) -> logging.Handler:
    """Send the ``cosim`` loggers to stderr: -1 (``--quiet``) errors only, 0 warnings,
    1 (``--verbose``) info, 2 and more debug. Returns the handler (for :func:`cli_session`)."""
    level = logging.ERROR if verbosity < 0 else {0: logging.WARNING, 1: logging.INFO}.get(verbosity, logging.DEBUG)
    root = logging.getLogger("cosim")
    handler = _Words()
    root.addHandler(handler)
    root.setLevel(level)
    root.propagate = False
    return handler


def show_warnings_once(logger_name: str = "cosim.cli") -> None:
    """Print each distinct warning once through logging as ``warning: <message>`` (no source line)."""
    seen: set[str] = set()
    log = logging.getLogger(logger_name)

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        text = str(message)
        if text not in seen:
            seen.add(text)
            log.warning(text)

    warnings.simplefilter("always")  # deduplicated by text here, whatever the source line
    warnings.showwarning = show


@contextlib.contextmanager
def cli_session(verbosity: int = 0, progress: bool | None = None) -> Iterator[None]:
    """The CLI's output settings for one command, restored afterwards (tests call ``main`` in-process)."""
    root = logging.getLogger("cosim")
    saved = (root.level, root.propagate, _choice, _cli_verbosity[0])
    with warnings.catch_warnings():
        handler = configure_logging(verbosity)
        show_warnings_once()
        set_progress(progress)
        _cli_verbosity[0] = verbosity
        try:
            yield
        finally:
            root.removeHandler(handler)
            root.setLevel(saved[0])
            root.propagate = saved[1]
            set_progress(saved[2])
            _cli_verbosity[0] = saved[3]


__all__ = ["bar", "cli_session", "configure_logging", "notice", "progress_on", "set_progress", "show_warnings_once", "working"]
