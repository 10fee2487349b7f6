"""Command-line options built from the library's config dataclasses, so that no default or help is written twice.

An option's default is the config field's default and its help is the field's entry in the class's Google-style
``Attributes:`` docstring section, with `` (default: X)`` appended from the field itself. A command lists the
fields that become options and, only where it differs from ``--kebab-case`` of the field name, the flag::

    from rtg._cli._config_args import Opt, add_config_arguments, config_from_args
    from rtg.bench.sim import SimBenchConfig
    from rtg.sim.config import SPLITS

    def add_arguments(parser):
        add_config_arguments(parser, SimBenchConfig, {
            "scenes": None, "frames": None, "steps": None, "seed": None,   # --scenes, --frames, ...
            "num_objects": "--objects",                                    # another flag
            "object_split": Opt("--split", choices=SPLITS),                # a flag, allowed values
        })

    def run(args):
        cfg = config_from_args(SimBenchConfig, args)  # SimBenchConfig.__post_init__ validates (ConfigError)

The option's type follows the field's annotation:

* ``int`` / ``float`` / ``str``: one value; ``X | None``: also the word ``none``;
* ``bool``: ``--x`` / ``--no-x`` (:class:`argparse.BooleanOptionalAction`); name the positive flag
  (``Opt("--crocoddyl")`` gives ``--crocoddyl`` / ``--no-crocoddyl`` for ``use_crocoddyl``);
* ``tuple[X, ...]`` (and ``tuple[X, X]``, ``list[X]``, ``Sequence[X]``): a comma list ``a,b,c`` (or, with
  ``Opt(repeat=True)``, a repeatable flag);
* ``tuple[tuple[X, X], ...]`` (points, e.g. a pixel polygon): the points separated by ``;``, each a comma list
  (``10,20;300,20;300,400``);
* ``Literal[...]``: those values as ``choices``; otherwise ``Opt(choices=CONSTANT)`` or the field's
  ``metadata={"choices": CONSTANT}`` names the module constant that holds the allowed values;
* a nested config dataclass: its name alone adds every sub-field as ``--<field>-<sub>``; a dotted name
  (``"generate.num_objects"``) adds one sub-field under its own name, with its default taken from the
  parent's default instance.

:func:`config_from_args` builds the config from the parsed options (fields without an option keep their
defaults; keyword overrides win), so the config's ``__post_init__`` validates and a bad value raises
:class:`rtg.errors.ConfigError`, which the ``rtg`` dispatcher prints as one line (exit status 1).

The parsed values are stored under private names (``<module>.<Class>:<field path>``, so two configs with a
``seed`` each stay apart); read them through :func:`config_from_args` / :func:`kwargs_from_args`, not as
``args.<field>``. Options that are no config's field (``--json``, ``--out``) are added with ``add_argument``.

A library function whose keyword parameters play the role of a config (``export_dexnet(...,
datapoints_per_file=...)``) works the same way: its signature gives the fields, its ``Args:`` section the help,
and :func:`kwargs_from_args` the keyword arguments to call it with.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import os
import re
import types
import typing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Opt", "add_config_arguments", "config_from_args", "kwargs_from_args", "docstring_entries"]


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING: Any = _Missing()
"""No value: a parameter without a default, an :class:`Opt` without a default, an unused repeatable flag."""


@dataclass(frozen=True)
class Opt:
    """How one config field becomes an option; every attribute is optional.

    Attributes:
        flag: the long option, e.g. ``"--objects"`` (default: ``--`` + the field name in kebab case).
        choices: allowed values (of each element, for a sequence field).
        metavar: the value's name in the usage line (default: the flag in capitals).
        default: a default of this command that differs from the field's (shown in the help).
        repeat: a sequence field given by repeating the flag (``--arch a --arch b``) instead of a comma list.
    """

    flag: str | None = None
    choices: Sequence[Any] | None = None
    metavar: str | None = None
    default: Any = _MISSING
    repeat: bool = False


# ---------------------------------------------------------------------------------------------------- docstrings

_ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(?:\([^)]*\))?\s*:\s*(.*)$")
_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`(~?)([^`]+)`")


def _clean(text: str) -> str:
    """RST markup out of a docstring text: roles -> their target, ``code`` -> code, whitespace collapsed."""
    text = _ROLE.sub(lambda m: m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2), text)
    text = text.replace("``", "")
    return " ".join(text.split())


def docstring_entries(doc: str | None, section: str = "Attributes") -> dict[str, str]:
    """The entries of one Google-style docstring section: ``{name: text}``.

    An entry is ``name: text`` at the section's indentation, continued on the lines indented further;
    ``a, b: text`` gives the text to both names. RST roles and literals are reduced to plain text.

    Args:
        doc: the docstring (``cls.__doc__``, ``func.__doc__``); ``None`` gives ``{}``.
        section: ``"Attributes"`` for a dataclass, ``"Args"`` for a function.

    Returns:
        Entry text per name, in the order written.
    """
    if not doc:
        return {}
    lines = inspect.cleandoc(doc).splitlines()
    start = next((i for i, line in enumerate(lines) if line.strip() == f"{section}:"), None)
    if start is None:
        return {}
    head = len(lines[start]) - len(lines[start].lstrip())
    out: dict[str, list[str]] = {}
    names: list[str] = []
    indent: int | None = None
    for line in lines[start + 1:]:
        if not line.strip():
            continue
        ind = len(line) - len(line.lstrip())
        if ind <= head:
            break  # the next section
        if indent is None:
            indent = ind
        m = _ENTRY.match(line.strip()) if ind == indent else None
        if m:
            names = [n.strip().lstrip("*") for n in m.group(1).split(",")]
            for n in names:
                out[n] = [m.group(2)]
        elif names:
            for n in names:
                out[n].append(line.strip())
    return {k: _clean(" ".join(v)) for k, v in out.items()}


# ---------------------------------------------------------------------------------------------------- fields


@dataclass(frozen=True)
class _Field:
    name: str
    annotation: Any
    default: Any
    help: str
    choices: Sequence[Any] | None


def _hints(obj: Any) -> dict[str, Any]:
    try:
        return typing.get_type_hints(obj)
    except Exception:  # an annotation that only resolves under TYPE_CHECKING: resolve one by one
        glob = getattr(inspect.getmodule(obj), "__dict__", {})
        raw = getattr(obj, "__annotations__", {})
        out = {}
        for k, v in raw.items():
            try:
                out[k] = eval(v, glob) if isinstance(v, str) else v  # noqa: S307 - the library's own annotations
            except Exception:
                out[k] = Any
        return out


def _fields(target: Any) -> dict[str, _Field]:
    """The fields of a config dataclass, or the parameters of a function, with default, type and help."""
    hints = _hints(target)
    if dataclasses.is_dataclass(target) and isinstance(target, type):
        docs = docstring_entries(target.__doc__, "Attributes")
        out = {}
        for f in dataclasses.fields(target):
            if f.default is not dataclasses.MISSING:
                default = f.default
            elif f.default_factory is not dataclasses.MISSING:
                default = f.default_factory()
            else:
                default = _MISSING
            out[f.name] = _Field(f.name, hints.get(f.name, Any), default, docs.get(f.name, ""),
                                 f.metadata.get("choices"))
        return out
    if callable(target):
        docs = docstring_entries(target.__doc__, "Args")
        out = {}
        for p in inspect.signature(target).parameters.values():
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            default = _MISSING if p.default is p.empty else p.default
            out[p.name] = _Field(p.name, hints.get(p.name, Any), default, docs.get(p.name, ""), None)
        return out
    raise TypeError(f"expected a config dataclass or a function, found {target!r}")


def _key(target: Any) -> str:
    return f"{target.__module__}.{target.__qualname__}"


def _dest(target: Any, path: str) -> str:
    return f"{_key(target)}:{path}"


# ---------------------------------------------------------------------------------------------------- types


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = len(args) < len(typing.get_args(tp))
        if any(a is str or a is Path or typing.get_origin(a) is os.PathLike or a is os.PathLike for a in args):
            return str, optional  # str | os.PathLike[str]: a path
        if len(args) == 1:
            return args[0], optional
        raise TypeError(f"unsupported union {tp!r}")
    return tp, False


def _scalar(tp: Any) -> tuple[Callable[[str], Any], Sequence[Any] | None]:
    """A parse function for one value of type ``tp``, and the choices a ``Literal`` gives."""
    if typing.get_origin(tp) is typing.Literal:
        values = typing.get_args(tp)
        return type(values[0]), values
    if tp in (int, float, str):
        return tp, None
    if tp is Path or tp is os.PathLike or typing.get_origin(tp) is os.PathLike:
        return str, None
    raise TypeError(f"unsupported option type {tp!r}")


def _sequence(tp: Any) -> tuple[Any, int | None] | None:
    """``(element type, fixed length or None)`` of a tuple/list/Sequence annotation, else None."""
    origin = typing.get_origin(tp)
    if origin not in (tuple, list, Sequence, typing.Sequence):
        return None
    args = typing.get_args(tp)
    if origin is tuple and args and args[-1] is not Ellipsis:
        if len(set(args)) != 1:
            raise TypeError(f"unsupported tuple type {tp!r}: mixed element types")
        return args[0], len(args)
    return (args[0] if args else str), None


def _none_or(parse: Callable[[str], Any]) -> Callable[[str], Any]:
    def f(text: str) -> Any:
        return None if text.strip().lower() == "none" else parse(text)

    f.__name__ = getattr(parse, "__name__", "value")
    return f


def _comma_list(parse: Callable[[str], Any], length: int | None, choices: Sequence[Any] | None,
                container: type) -> Callable[[str], Any]:
    def f(text: str) -> Any:
        items = [parse(x.strip()) for x in text.split(",") if x.strip()]
        if length is not None and len(items) != length:
            raise argparse.ArgumentTypeError(f"expected {length} comma-separated values, found {len(items)}")
        if choices is not None:
            bad = [x for x in items if x not in choices]
            if bad:
                raise argparse.ArgumentTypeError(
                    f"invalid choice: {bad[0]!r} (choose from {', '.join(map(str, choices))})")
        return container(items)

    f.__name__ = "comma list"
    return f


def _point_list(parse_point: Callable[[str], Any], length: int | None) -> Callable[[str], Any]:
    def f(text: str) -> Any:
        points = tuple(parse_point(x) for x in text.split(";") if x.strip())
        if length is not None and len(points) != length:
            raise argparse.ArgumentTypeError(f"expected {length} ';'-separated points, found {len(points)}")
        return points

    f.__name__ = "point list"
    return f


class _Append(argparse.Action):
    """A repeatable flag of a sequence field: each use adds its (comma-separated) values."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        cur = getattr(namespace, self.dest, _MISSING)
        setattr(namespace, self.dest, (() if cur is _MISSING else tuple(cur)) + tuple(values))


def _show(value: Any, flag: str) -> str:
    if isinstance(value, bool):
        return flag if value else "--no-" + flag[2:]
    if isinstance(value, tuple | list):
        return ",".join(map(str, value))
    if value is None:
        return "none"
    return str(value)


# ---------------------------------------------------------------------------------------------------- options


def _as_opt(spec: str | Opt | None) -> Opt:
    if spec is None:
        return Opt()
    if isinstance(spec, str):
        return Opt(flag=spec)
    if isinstance(spec, Opt):
        return spec
    raise TypeError(f"expected a flag, an Opt or None, found {spec!r}")


def _add_one(container: argparse._ActionsContainer, target: Any, path: str, fld: _Field, default: Any,
             opt: Opt) -> None:
    flag = opt.flag or "--" + fld.name.replace("_", "-")
    if not flag.startswith("--"):
        raise TypeError(f"{path}: expected a long option ('--name'), found {flag!r}")
    if opt.default is not _MISSING:
        default = opt.default
    tp, optional = _strip_optional(fld.annotation)
    if tp is Any and default is not _MISSING and default is not None:
        tp = type(default)
    text = fld.help.rstrip(".").replace("%", "%%")
    kw: dict[str, Any] = {"dest": _dest(target, path)}
    if default is _MISSING:
        kw["required"] = True
        help_default = ""
    else:
        kw["default"] = default
        help_default = f"(default: {_show(default, flag)})".replace("%", "%%")
        if default is None and "default" in text:
            help_default = ""  # the entry says what None means ("default: the model's own")
    choices = opt.choices if opt.choices is not None else fld.choices
    metavar = opt.metavar or flag[2:].upper().replace("-", "_")
    if tp is bool:
        kw["action"] = argparse.BooleanOptionalAction
    elif (seq := _sequence(tp)) is not None and (point := _sequence(seq[0])) is not None:
        parse, _ = _scalar(point[0])
        kw["type"] = _point_list(_comma_list(parse, point[1], None, tuple), seq[1])
        kw["metavar"] = opt.metavar or ",".join("ABCDEFGH"[: point[1] or 2]) + ";..."
    elif (seq := _sequence(tp)) is not None:
        elem, length = seq
        parse, lit = _scalar(elem)
        choices = choices if choices is not None else lit
        container_type = list if typing.get_origin(tp) is list else tuple
        kw["type"] = _comma_list(parse, length, choices, container_type)
        kw["metavar"] = ("{" + ",".join(map(str, choices)) + "}" if choices is not None else metavar) + ",..."
        if opt.repeat:
            kw["action"] = _Append
            kw["default"] = _MISSING
            text += " (repeatable)"
    else:
        parse, lit = _scalar(tp)
        kw["type"] = _none_or(parse) if optional else parse
        choices = choices if choices is not None else lit
        if choices is not None:
            kw["choices"] = tuple(choices) + ((None,) if optional and None not in choices else ())
            if opt.metavar or optional:
                kw["metavar"] = opt.metavar or "{" + ",".join(_show(c, flag) for c in kw["choices"]) + "}"
        else:
            kw["metavar"] = metavar
    kw["help"] = " ".join(x for x in (text, help_default) if x) or None
    container.add_argument(flag, **kw)


def add_config_arguments(
    parser: argparse._ActionsContainer,
    target: type | Callable[..., Any],
    fields: Iterable[str] | Mapping[str, str | Opt | None] | None = None,
    *,
    exclude: Iterable[str] = (),
    _base: tuple[Any, str, Any] | None = None,
) -> None:
    """Add one option per selected field of a config dataclass (or keyword parameter of a function).

    Args:
        parser: the parser, an argument group or a mutually exclusive group.
        target: the config dataclass (or the library function).
        fields: the fields that become options, in order: names, or ``{name: flag | Opt | None}``. A dotted
            name selects one sub-field of a nested config under its own name; a nested config's name alone adds
            all its sub-fields as ``--<field>-<sub>``. ``None``: every field.
        exclude: fields left out when ``fields`` is ``None``.

    Raises:
        TypeError: a field's type has no option form (a dict, a callable), or an unknown field name.
        argparse.ArgumentError: two options with the same flag.
    """
    all_fields = _fields(target)
    if fields is None:
        specs: dict[str, str | Opt | None] = {n: None for n in all_fields if n not in set(exclude)}
    elif isinstance(fields, Mapping):
        specs = dict(fields)
    else:
        specs = {n: None for n in fields}
    root, prefix, defaults = _base if _base is not None else (target, "", None)
    for name, spec in specs.items():
        head, _, rest = name.partition(".")
        if head not in all_fields:
            raise TypeError(f"{target.__qualname__} has no field {head!r}")
        fld = all_fields[head]
        default = fld.default if defaults is None else getattr(defaults, head)
        sub_type, _ = _strip_optional(fld.annotation)
        nested = dataclasses.is_dataclass(sub_type) and isinstance(sub_type, type)
        if rest:
            if not nested:
                raise TypeError(f"{target.__qualname__}.{head} is not a nested config (in {name!r})")
            add_config_arguments(parser, sub_type, {rest: spec}, _base=(root, f"{prefix}{head}.", default))
        elif nested and spec is None:
            sub = _fields(sub_type)
            opts = {n: Opt(flag=f"--{head}-{n}".replace("_", "-")) for n in sub}
            add_config_arguments(parser, sub_type, opts, _base=(root, f"{prefix}{head}.", default))
        else:
            try:
                _add_one(parser, root, prefix + head, fld, default, _as_opt(spec))
            except TypeError as exc:
                raise TypeError(f"{target.__qualname__}.{head}: {exc}") from exc


def _given(target: Any, args: argparse.Namespace) -> dict[str, Any]:
    """``{field path: value}`` of the options :func:`add_config_arguments` added for ``target``."""
    key = _key(target) + ":"
    return {d[len(key):]: v for d, v in vars(args).items() if d.startswith(key) and v is not _MISSING}


def _build(cls: type, values: dict[str, Any], overrides: Mapping[str, Any], base: Any) -> Any:
    kw: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        sub = {k[len(f.name) + 1:]: v for k, v in values.items() if k.startswith(f.name + ".")}
        ov = overrides.get(f.name, _MISSING)
        if sub or isinstance(ov, Mapping) and dataclasses.is_dataclass(_field_type(cls, f.name)):
            nested_base = getattr(base, f.name) if base is not None else _fields(cls)[f.name].default
            ov_map = ov if isinstance(ov, Mapping) else {}
            kw[f.name] = _build(_field_type(cls, f.name), sub, ov_map, nested_base)
        elif ov is not _MISSING:
            kw[f.name] = ov
        elif f.name in values:
            kw[f.name] = values[f.name]
    unknown = set(overrides) - {f.name for f in dataclasses.fields(cls)}
    if unknown:
        raise TypeError(f"{cls.__qualname__} has no field {sorted(unknown)[0]!r}")
    return dataclasses.replace(base, **kw) if base is not None else cls(**kw)


def _field_type(cls: type, name: str) -> Any:
    return _strip_optional(_hints(cls).get(name, Any))[0]


def config_from_args(cls: type, args: argparse.Namespace, /, **overrides: Any) -> Any:
    """The config built from the options :func:`add_config_arguments` added for ``cls``.

    Fields without an option keep their defaults; ``overrides`` (field name -> value; for a nested config a
    value or a dict of its fields) win over the options.

    Raises:
        ConfigError: from the config's ``__post_init__`` (a bad value).
    """
    return _build(cls, _given(cls, args), overrides, None)


def kwargs_from_args(func: Callable[..., Any], args: argparse.Namespace, /, **overrides: Any) -> dict[str, Any]:
    """Keyword arguments for ``func`` from the options :func:`add_config_arguments` added for it, then
    ``overrides``."""
    kw = _given(func, args)
    kw.update(overrides)
    return kw
