"""The ``cosim`` command line. Each subcommand lives in its own module and is
imported only when invoked, so ``cosim --help`` stays fast and one area's
import error does not break the others."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# subcommand -> (module, one-line help). Each module defines
# ``add_arguments(parser)`` and ``run(args) -> int``.
COMMANDS: dict[str, tuple[str, str]] = {
    "models": ("cosim.models_command", "list the registered models with their paper equations"),
    "field": ("cosim.fields.command", "solve a guidance field file and plot it"),
    "run": ("cosim.study.command", "run a study file: results, plots and checks"),
    "linearize": ("cosim.linearize_command", "linearize a study's closed loop and report stability"),
    "export": ("cosim.export.command", "export a model, field or study loop as an FMU"),
    "build-fmus": ("cosim.export.build_command", "rebuild every FMU in fmus/"),
    "export-ssp": ("cosim.export.ssp_command", "export a study's composition as an SSP archive"),
    "examples": ("cosim.examples_command", "list or copy the shipped paper studies, fields and examples"),
    "sweep": ("cosim.sweep.command", "run a study over grids, seeds and random parameters on Dask"),
}


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors as one ``error:`` line (exit 2), like every other error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    from cosim import __version__

    parser = _Parser(prog="cosim", description="hpf-cosim: co-simulation of robots guided by harmonic potential fields")
    parser.add_argument("--version", action="version", version=f"cosim (hpf-cosim) {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, helptext) in COMMANDS.items():
        sub.add_parser(name, help=helptext, add_help=False)
    return parser


def _output_options() -> argparse.ArgumentParser:
    """The options every command takes: progress bars and how much is logged (all on stderr)."""
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_argument_group("output")
    group.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                       help="progress bars on stderr (default: on when stderr is a terminal; "
                            "overrides a study's simulation.progress)")
    loud = group.add_mutually_exclusive_group()
    loud.add_argument("-q", "--quiet", action="store_true", help="print errors only (no warnings)")
    loud.add_argument("-v", "--verbose", action="count", default=0, help="also print what is being done (-vv: debug)")
    return common


def user_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean bad input (reported as one ``error:`` line, exit 2), not a bug."""
    from cosim.blocks.fmu_api import FMUError
    from cosim.errors import CompositionError
    from cosim.export.description import ExportError
    from cosim.expressions import ExpressionError
    from cosim.fields.errors import FieldError
    from cosim.linearize import LinearizationError
    from cosim.model import ModelError
    from cosim.models import UnknownModelError
    from cosim.outdir import OutputError
    from cosim.study.loader import StudyError

    return (StudyError, FieldError, FMUError, ExportError, CompositionError, ExpressionError, ModelError,
            UnknownModelError, LinearizationError, OutputError, FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError,
            PermissionError)


def _message(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot raise again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (captured in tests)
        pass
    finally:
        os.close(devnull)


def main(argv: list[str] | None = None) -> int:
    command_line = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    if command_line and argv[:1] == ["build-fmus"]:  # deterministic builds: one BLAS kernel on every machine
        from cosim.export.build_command import reexec_with_reference_blas

        reexec_with_reference_blas(argv)
    if not argv or argv[0] not in COMMANDS:
        parser = _parser()
        if argv and not argv[0].startswith("-"):
            parser.error(f"unknown command {argv[0]!r}; choose from {', '.join(COMMANDS)}")
        parser.parse_args(argv)
        parser.print_help()
        return 2
    name, rest = argv[0], argv[1:]
    module_name, helptext = COMMANDS[name]
    module = importlib.import_module(module_name)
    sub = _Parser(prog=f"cosim {name}", description=helptext, parents=[_output_options()])
    module.add_arguments(sub)
    args = sub.parse_args(rest)
    from cosim.hugepages import no_huge_pages
    from cosim.progress import cli_session

    with cli_session(-1 if args.quiet else args.verbose, args.progress), no_huge_pages():
        try:
            return int(module.run(args) or 0)
        except user_errors() as exc:
            for line in getattr(exc, "all_messages", None) or [_message(exc)]:
                print(f"error: {line}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("error: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:  # `cosim ... | head`: the reader left; say nothing more
            _silence_stdout()
            return 141  # 128 + SIGPIPE, what a shell reports for a tool ended by the closed pipe


if __name__ == "__main__":
    sys.exit(main())
