"""The rtg command: help, unknown commands, not-built subcommands, and a tiny real run."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rtg.cli import COMMANDS, main


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for c in COMMANDS:
        assert " ".join(c.words) in out


def test_unknown_command_is_an_error(capsys):
    assert main(["frobnicate"]) == 2
    assert "unknown command" in capsys.readouterr().err


def test_group_without_subcommand_lists_choices(capsys):
    assert main(["bench"]) == 2
    assert "sim" in capsys.readouterr().err


def test_every_registered_module_has_the_hooks():
    import importlib

    for c in COMMANDS:
        if importlib.util.find_spec(f"rtg._cli.{c.module}") is None:
            continue  # reported as "not built yet" by the dispatcher
        mod = importlib.import_module(f"rtg._cli.{c.module}")
        assert callable(mod.add_arguments) and callable(mod.run), c.module


@pytest.mark.parametrize("argv", [["--version"], ["render", "--help"]])
def test_console_script_runs(argv):
    r = subprocess.run([sys.executable, "-m", "rtg.cli", *argv], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
