"""The CLI's output discipline: progress on stderr only (and only when asked or on a terminal),
logging levels, warnings once in the CLI's words, every error one ``error:`` line with exit 2."""

from __future__ import annotations

import logging
import pathlib
import shutil
import subprocess
import sys
import time
import warnings

import pytest
import yaml

from cosim import progress
from cosim.cli import main


FIELDS = pathlib.Path(__file__).resolve().parents[3] / "studies" / "fields"


@pytest.fixture
def no_delay(monkeypatch):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "WORKING_DELAY", 0.0)


def test_progress_follows_the_flag_then_the_request_then_the_terminal(monkeypatch):
    class Tty:
        def __init__(self, tty):
            self.tty = tty

        def isatty(self):
            return self.tty

    monkeypatch.setattr(sys, "stderr", Tty(False))
    assert progress.progress_on() is False and progress.progress_on(True) is True
    monkeypatch.setattr(sys, "stderr", Tty(True))
    assert progress.progress_on() is True and progress.progress_on(False) is False
    progress.set_progress(False)
    try:
        assert progress.progress_on(True) is False
        progress.set_progress(True)
        monkeypatch.setattr(sys, "stderr", Tty(False))
        assert progress.progress_on(False) is True
    finally:
        progress.set_progress(None)


def test_run_progress_goes_to_stderr_never_into_the_checks_table(study_file, tmp_path, capsys, no_delay):
    assert main(["run", str(study_file), "--out", str(tmp_path / "a"), "--progress"]) == 0
    out, err = capsys.readouterr()
    assert "160/160" not in out and "\r" not in out and "y shrinks" in out
    assert "/200 [" in err and "tiny:" in err and "step/s" in err  # the fused run's bar: 2 s at 0.01 s
    assert main(["run", str(study_file), "--out", str(tmp_path / "b"), "--no-progress"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["run", str(study_file), "--out", str(tmp_path / "c")]) == 0  # stderr is no terminal here
    assert capsys.readouterr().err == ""


def test_study_key_turns_progress_on_and_the_flag_wins(study_file, tmp_path, capsys, no_delay):
    keyed = tmp_path / "keyed.yaml"
    keyed.write_text(study_file.read_text().replace("  fused: true\n", "  fused: true\n  progress: true\n"))
    assert main(["run", str(keyed), "--out", str(tmp_path / "a")]) == 0
    assert "/200 [" in capsys.readouterr().err
    assert main(["run", str(keyed), "--out", str(tmp_path / "b"), "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_working_shows_elapsed_time_only_when_slow(capsys):
    progress.set_progress(True)
    try:
        with progress.working("solving", delay=0.05):
            time.sleep(0.3)
        with progress.working("quick", delay=5.0):
            pass
    finally:
        progress.set_progress(None)
    err = capsys.readouterr().err
    assert "solving (" in err and err.endswith(" s)\n") and "quick" not in err


def test_field_solve_shows_progress(tmp_path, capsys, no_delay):
    studies = FIELDS
    data = yaml.safe_load((studies / "maze.yaml").read_text())
    (tmp_path / "maze.yaml").write_text(yaml.safe_dump(data))
    shutil.copy(studies / data["workspace"]["map"]["file"], tmp_path)
    assert main(["field", str(tmp_path / "maze.yaml"), "--out", str(tmp_path / "o"), "--no-plot", "--progress"]) == 0
    err = capsys.readouterr().err
    assert "solving field" in err and "Traceback" not in err
    assert main(["field", str(tmp_path / "maze.yaml"), "--out", str(tmp_path / "o2"), "--no-plot", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_an_analytic_field_without_plot_says_it_wrote_no_files(tmp_path, capsys):
    studies = pathlib.Path(__file__).resolve().parents[3] / "studies" / "fields"
    assert main(["field", str(studies / "centerline_7_2.yaml"), "--out", str(tmp_path / "o"), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "nothing to solve" in out and f"wrote no files to {tmp_path / 'o'}:" in out and "wrote  to" not in out
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [".hpf-cosim-output"]


def test_a_warning_is_shown_once_in_words(capsys):
    """(The flat-multigrid FieldWarning this used to exercise no longer exists: fields resolve everywhere.)"""
    import warnings

    from cosim.progress import cli_session

    with cli_session():
        for _ in range(3):
            warnings.warn("the same thing, three times", UserWarning)
        warnings.warn("the same thing, three times", UserWarning)  # another source line
    err = capsys.readouterr().err
    assert err.count("the same thing, three times") == 1
    assert err.startswith("warning:") and "warnings.warn" not in err and "UserWarning" not in err


def test_cli_session_logs_in_words_and_restores(capsys):
    log = logging.getLogger("cosim.somewhere")
    root = logging.getLogger("cosim")
    before = (root.level, root.propagate, list(root.handlers))
    with progress.cli_session(verbosity=1):
        log.info("solving")
        log.debug("detail")
        warnings.warn("same thing", UserWarning)
        warnings.warn("same thing", UserWarning)
    assert capsys.readouterr().err == "info: solving\nwarning: same thing\n"
    with progress.cli_session(verbosity=2):
        log.debug("detail")
    with progress.cli_session(verbosity=-1):
        log.warning("hidden")
        log.error("shown")
    assert capsys.readouterr().err == "debug: detail\nerror: shown\n"
    assert (root.level, root.propagate, list(root.handlers)) == before


@pytest.mark.parametrize("argv, words", [
    (["models", "nosuch"], "no registered model 'nosuch'; known: "),
    (["run", "no/such/study.yaml"], "no/such/study.yaml: cannot read the study"),
    (["run"], "cosim run: the following arguments are required: study"),
    (["field", "no_such_field.yaml", "--out", "o"], "no_such_field.yaml"),
    (["linearize", "--model", "nosuch"], "no registered model 'nosuch'"),
    (["export", "nosuch"], "nosuch"),
    (["export-ssp", "nosuch.yaml"], "nosuch.yaml: no such file"),
    (["build-fmus", "--studies", "nosuchdir"], "--studies nosuchdir: no such folder"),
    (["nosuch"], "unknown command 'nosuch'"),
])
def test_every_command_reports_errors_as_one_line_with_exit_2(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) if argv in (["run"], ["nosuch"]) else _nothing() as raised:
        code = main(argv)
    if raised is not None:
        code = raised.value.code
    out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ") and words in err, err
    assert "Traceback" not in err and out == ""
    assert list(tmp_path.iterdir()) == []  # nothing written


class _nothing:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def test_version_and_python_dash_m():
    from cosim import __version__

    proc = subprocess.run([sys.executable, "-m", "cosim", "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"cosim (hpf-cosim) {__version__}"


@pytest.mark.parametrize("argv", [["examples", "list"], ["models"]])
def test_a_reader_that_leaves_early_ends_the_listing_quietly(argv):
    """`cosim examples list | head -1`: no BrokenPipeError traceback, the shell's SIGPIPE status.
    The reading end is closed before the command (still importing) writes, so its first write fails."""
    proc = subprocess.Popen([sys.executable, "-m", "cosim", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err
