"""The rtg command: help, unknown commands, every registered module, defaults in --help, and a tiny real run."""

from __future__ import annotations

import argparse
import importlib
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


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c.words))
def test_every_registered_module_imports_and_has_the_hooks(command):
    """A typo in the command table fails here: every module exists, imports and declares its options."""
    mod = importlib.import_module(f"rtg._cli.{command.module}")  # ModuleNotFoundError on a missing module
    assert callable(mod.add_arguments) and callable(mod.run), command.module
    parser = argparse.ArgumentParser(prog=f"rtg {' '.join(command.words)}")
    mod.add_arguments(parser)  # also catches two options with the same flag


# rtg episodes and demo do not show every default yet (their configs are being rewritten)
_HAND_WRITTEN: set[tuple[str, ...]] = set()


@pytest.mark.parametrize("command", [
    pytest.param(c, marks=pytest.mark.xfail(strict=True, reason="defaults not yet from the config"))
    if c.words in _HAND_WRITTEN else c for c in COMMANDS], ids=lambda c: " ".join(c.words))
def test_every_option_shows_its_default(command):
    mod = importlib.import_module(f"rtg._cli.{command.module}")
    parser = argparse.ArgumentParser(prog=f"rtg {' '.join(command.words)}")
    mod.add_arguments(parser)
    for action in parser._actions:
        shown = action.default not in (None, False, argparse.SUPPRESS) and not action.required
        if shown and action.option_strings:
            assert action.help and "default" in action.help, (command.words, action.option_strings)


def test_help_shows_the_config_defaults(capsys):
    """``--help`` takes each default from the config: ``rtg train``'s are TrainConfig's."""
    from rtg.grasp_net.train import TrainConfig

    with pytest.raises(SystemExit):
        main(["train", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    cfg = TrainConfig()
    assert f"(default: {cfg.lr_decay})" in out and f"(default: {cfg.epochs})" in out
    assert f"(default: {cfg.arch})" in out and "(default: --augment)" in out


def test_a_bad_config_value_is_a_one_line_error(capsys):
    assert main(["bench", "sim", "--scenes", "0"]) == 1
    err = capsys.readouterr().err.strip()
    assert "SimBenchConfig.scenes" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("argv", [["--version"], ["render", "--help"]])
def test_console_script_runs(argv):
    r = subprocess.run([sys.executable, "-m", "rtg.cli", *argv], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
