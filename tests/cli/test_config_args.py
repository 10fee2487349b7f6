"""Options built from config dataclasses: docstring help, field defaults, types, round trips, validation."""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import pytest

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args, docstring_entries, kwargs_from_args
from rtg.errors import ConfigError

SHAPES = ("box", "ball")


@dataclass(frozen=True)
class Inner:
    """A nested config.

    Attributes:
        width: pixels.
        noise: metres.
    """

    width: int = 640
    noise: float = 0.0


@dataclass(frozen=True)
class Toy:
    """A config for the tests.

    Attributes:
        count: how many things; the help
            goes on over two lines.
        rate: a rate in [0, 1], 50 % by default.
        name: a :class:`rtg.sim.SimConfig` name, ``"x"`` or ``"y"``.
        limit: an optional limit (None: no limit).
        enabled: switch it on.
        quiet: switch it off.
        sizes: comma-separated sizes.
        pair: a fixed pair.
        shape: one of :data:`~tests.cli.test_config_args.SHAPES`.
        mode: a literal.
        lo, hi: a range.
        inner: the nested config.

    Returns:
        nothing (not an attribute).
    """

    count: int = 3
    rate: float = 0.5
    name: str = "x"
    limit: int | None = None
    enabled: bool = False
    quiet: bool = True
    sizes: tuple[int, ...] = (1, 2)
    pair: tuple[float, float] = (0.1, 0.2)
    shape: str = field(default="box", metadata={"choices": SHAPES})
    mode: Literal["a", "b"] = "a"
    lo: float = 0.0
    hi: float = 1.0
    inner: Inner = Inner(width=320)

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ConfigError(f"Toy.count: expected an int >= 1, found {self.count}")


def _parser(*specs: object) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="t")
    for target, fields in specs:
        add_config_arguments(p, target, fields)
    return p


def test_docstring_entries() -> None:
    d = docstring_entries(Toy.__doc__)
    assert d["count"] == "how many things; the help goes on over two lines."
    assert d["name"] == 'a rtg.sim.SimConfig name, "x" or "y".'
    assert d["shape"] == "one of SHAPES."
    assert d["lo"] == d["hi"] == "a range."
    assert "nothing" not in " ".join(d.values()) and list(d)[-1] == "inner"
    args = docstring_entries(kwargs_from_args.__doc__, "Args")
    assert args == {}  # no Args section
    g = docstring_entries('''Doc.

        Args:
            a (int): first,
                continued.
            b: second.

        Returns:
            r: not an argument.
        ''', "Args")
    assert g == {"a": "first, continued.", "b": "second."}
    assert docstring_entries(None) == {} and docstring_entries("no sections") == {}


def test_defaults_and_help_come_from_the_fields() -> None:
    p = _parser((Toy, None))
    defaults = {a.option_strings[0]: a for a in p._actions if a.option_strings and a.dest != "help"}
    assert defaults["--count"].default == Toy().count and defaults["--rate"].default == Toy().rate
    assert defaults["--inner-width"].default == 320  # the parent's default instance, not Inner()
    text = " ".join(p.format_help().split())
    assert "how many things; the help goes on over two lines (default: 3)" in text
    assert "a rate in [0, 1], 50 % by default (default: 0.5)" in text
    assert "(default: --no-enabled)" in text and "(default: --quiet)" in text
    assert "(default: 1,2)" in text and "{box,ball}" in text and "{a,b}" in text


def test_no_flags_round_trip_to_the_defaults() -> None:
    assert config_from_args(Toy, _parser((Toy, None)).parse_args([])) == Toy()
    from rtg.grasp_net.train import TrainConfig

    assert config_from_args(TrainConfig, _parser((TrainConfig, None)).parse_args([])) == TrainConfig()


def test_values_parse_by_type() -> None:
    p = _parser((Toy, {"count": None, "limit": None, "sizes": None, "pair": None, "shape": None, "mode": None,
                       "name": "--label", "inner": None}))
    cfg = config_from_args(Toy, p.parse_args(["--count", "5", "--limit", "7", "--sizes", "4, 5,6", "--pair", "1,2",
                                             "--shape", "ball", "--mode", "b", "--label", "z", "--inner-noise",
                                             "0.01"]))
    assert (cfg.count, cfg.limit, cfg.sizes, cfg.pair, cfg.shape, cfg.mode, cfg.name) == (
        5, 7, (4, 5, 6), (1.0, 2.0), "ball", "b", "z")
    assert cfg.inner == Inner(width=320, noise=0.01)
    assert config_from_args(Toy, p.parse_args(["--limit", "none"])).limit is None
    for bad in (["--pair", "1,2,3"], ["--shape", "cone"], ["--count", "x"], ["--mode", "c"]):
        with pytest.raises(SystemExit):
            p.parse_args(bad)


def test_bools() -> None:
    p = _parser((Toy, {"enabled": None, "quiet": Opt("--loud")}))
    assert config_from_args(Toy, p.parse_args(["--enabled"])).enabled is True
    assert config_from_args(Toy, p.parse_args(["--enabled", "--no-enabled"])).enabled is False
    assert config_from_args(Toy, p.parse_args(["--no-loud"])).quiet is False
    assert config_from_args(Toy, p.parse_args([])).quiet is True


def test_selected_sub_fields_overrides_and_command_defaults() -> None:
    p = _parser((Toy, {"inner.width": "--width", "count": Opt(default=9), "sizes": Opt(repeat=True)}))
    a = p.parse_args([])
    assert config_from_args(Toy, a) == dataclasses.replace(Toy(), count=9)
    a = p.parse_args(["--width", "100", "--sizes", "1", "--sizes", "2,3"])
    cfg = config_from_args(Toy, a, rate=0.25, inner={"noise": 0.5})
    assert cfg.inner == Inner(width=100, noise=0.5) and cfg.rate == 0.25 and cfg.sizes == (1, 2, 3)
    with pytest.raises(TypeError, match="no field"):
        config_from_args(Toy, a, nope=1)
    with pytest.raises(TypeError, match="no field"):
        _parser((Toy, ["nope"]))


def test_a_bad_value_raises_config_error() -> None:
    p = _parser((Toy, ["count"]))
    with pytest.raises(ConfigError, match="Toy.count"):
        config_from_args(Toy, p.parse_args(["--count", "0"]))
    from rtg.grasp_net.train import TrainConfig

    p = _parser((TrainConfig, ["lr_decay"]))
    with pytest.raises(ConfigError, match="TrainConfig.lr_decay"):
        config_from_args(TrainConfig, p.parse_args(["--lr-decay", "1.5"]))


def _work(data: str, *, steps: int = 4, scale: float | None = None, tags: tuple[str, ...] = ("a",)) -> dict:
    """A library function whose keywords act as a config.

    Args:
        data: the input.
        steps: how many steps.
        scale: a scale (default: none).
        tags: labels.
    """
    return {"data": data, "steps": steps, "scale": scale, "tags": tags}


def test_function_keywords() -> None:
    p = _parser((_work, {"data": "--input", "steps": None, "scale": None, "tags": None}))
    assert "--input" in p.format_help() and "how many steps (default: 4)" in " ".join(p.format_help().split())
    with pytest.raises(SystemExit):
        p.parse_args([])  # a parameter without a default is a required option
    kw = kwargs_from_args(_work, p.parse_args(["--input", "f", "--tags", "x,y"]))
    assert _work(**kw) == {"data": "f", "steps": 4, "scale": None, "tags": ("x", "y")}


def test_two_configs_with_the_same_field_names_keep_apart() -> None:
    p = argparse.ArgumentParser()
    add_config_arguments(p, Toy, ["count"])
    add_config_arguments(p, Inner, {"width": "--inner-w"})
    a = p.parse_args(["--count", "4", "--inner-w", "8"])
    assert config_from_args(Toy, a).count == 4 and config_from_args(Inner, a) == Inner(width=8)
    with pytest.raises(argparse.ArgumentError):
        add_config_arguments(p, Inner, {"width": "--count"})  # a flag taken twice
