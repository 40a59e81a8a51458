"""Reading scenario files: TOML with a clear error, and preset/file/override layering.

Every scenario (``ibs_deorbit``, ``hovering``) resolves its configuration the same way: a
preset shipped with the package, then the user's TOML file, then command-line overrides, each
merged table by table. Each table then becomes a frozen dataclass through
:func:`build_table`: strict TOML types (a boolean is not a number), then the dataclass's own
physical rules, every error naming ``table.field``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from proxops.validation import InputError, require_choice

__all__ = ["build_table", "check_field_type", "layered_config", "merge_tables", "read_toml"]

T = TypeVar("T")


def read_toml(path: str | Path, field: str) -> dict[str, Any]:
    """Parse a TOML file; a missing or malformed file raises InputError naming ``field``."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(field, str(path), "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(field, str(path), f"is not valid TOML: {exc}") from None


def merge_tables(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` on top of ``base``: tables are merged key by key, other values replaced."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in over.items():
        out[k] = {**out[k], **v} if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def layered_config(preset_dir: Path, presets: tuple[str, ...], preset: str,
                   config: str | Path | None = None,
                   overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Plain data of a scenario: ``preset`` (a name among ``presets``, read from
    ``preset_dir``), then the TOML file ``config`` (which also names the scenario, by its own
    ``name`` or its file name), then ``overrides``."""
    require_choice("preset", preset, presets)
    data = read_toml(Path(preset_dir) / f"{preset}.toml", "preset")
    if config is not None:
        own = read_toml(Path(config), "config")
        data = merge_tables(data, own)
        data["name"] = own.get("name", Path(config).stem)
    if overrides:
        data = merge_tables(data, overrides)
    return data


# ---------------------------------------------------------------------------------------------
# one table of a scenario file -> one validated dataclass (strict types, the field named)


def _kind(default: Any) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "str"
    if isinstance(default, tuple):
        return "vector"
    return "any"


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def check_field_type(field: str, value: Any, default: Any) -> Any:
    """Check that ``value`` has the TOML type of the field's ``default``; return it (a list
    becomes a tuple). A boolean is not a number and a number is not a boolean; an integer
    field takes no float; a float field takes integers; a vector field takes a list of
    numbers. Non-finite numbers are refused here for every numeric field."""
    kind = _kind(default)
    if kind == "bool":
        if not isinstance(value, bool):
            raise InputError(field, value, "must be true or false")
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(field, value, "must be an integer")
    elif kind == "float":
        if not _is_number(value):
            raise InputError(field, value, f"must be a number, not {_type_name(value)}")
        if not math.isfinite(value):
            raise InputError(field, value, "must be finite (no NaN or inf)")
        return float(value)
    elif kind == "str":
        if not isinstance(value, str):
            raise InputError(field, value, f"must be a string, not {_type_name(value)}")
    elif kind == "vector":
        if not isinstance(value, list | tuple):
            raise InputError(field, value, f"must be a list of numbers, not {_type_name(value)}")
        for v in value:
            if not _is_number(v):
                raise InputError(field, value, f"must be a list of numbers ({v!r} is "
                                 f"{_type_name(v)})")
            if not math.isfinite(v):
                raise InputError(field, value, "must be finite (no NaN or inf)")
        return tuple(value)
    return value


def _type_name(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a table", tuple: "a list"}.get(type(v),
                                                                  f"a {type(v).__name__}")


def build_table(cls: type[T], data: Mapping[str, Any], prefix: str) -> T:
    """Build dataclass ``cls`` from the TOML table ``data`` named ``prefix``.

    Unknown keys, wrong types (see :func:`check_field_type`) and the dataclass's own rules
    (its ``__post_init__`` raising :class:`InputError`) all fail with an error naming
    ``prefix.field``. This is the one helper every scenario's schema uses, so that a new
    scenario gets strict types by declaring its tables as frozen dataclasses with defaults.
    """
    if not isinstance(data, Mapping):
        raise InputError(prefix, data, "must be a table")
    flds = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(flds))
    if unknown:
        raise InputError(f"{prefix}.{unknown[0]}", data[unknown[0]],
                         f"is not a {prefix} setting (known: {', '.join(sorted(flds))})")
    clean: dict[str, Any] = {}
    for key, value in data.items():
        f = flds[key]
        default = (f.default if f.default is not dataclasses.MISSING
                   else f.default_factory() if f.default_factory is not dataclasses.MISSING
                   else None)
        clean[key] = check_field_type(f"{prefix}.{key}", value, default)
    try:
        return cls(**clean)
    except InputError as exc:
        field = exc.field if exc.field.startswith(f"{prefix}.") else f"{prefix}.{exc.field}"
        raise InputError(field, exc.value, exc.rule) from None
