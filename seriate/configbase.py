"""Typed, validated configuration sections (dataclasses) and their loading from TOML.

A section is a dataclass whose fields are declared with :func:`param`, which records the allowed
range or choices, the unit and a one-line description. :func:`validate` checks a section (and
nested sections) and raises :class:`~seriate.errors.ConfigError` naming the field and what is
allowed. Sections live next to the code they configure (``seriate/world/config.py`` ...); the
top-level :class:`seriate.config.Config` composes them.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any, Mapping

from .errors import ConfigError


def param(
    default: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple | None = None,
    unit: str = "",
    doc: str = "",
) -> Any:
    """Declare a configuration field with its allowed range (``lo``..``hi``) or ``choices``."""
    meta = dict(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, choices=choices, unit=unit, doc=doc)
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def section(cls: type) -> Any:
    """Declare a nested section field whose default is ``cls()``."""
    return dataclasses.field(default_factory=cls, metadata={"section": True})


def _allowed(meta: Mapping[str, Any]) -> str:
    if meta.get("choices") is not None:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "" if lo is None else f"{lo} {'<' if meta.get('lo_open') else '<='} "
    right = "" if hi is None else f" {'<' if meta.get('hi_open') else '<='} {hi}"
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    return f"{left}x{right}{unit}" if (lo is not None or hi is not None) else "any value"


def _check_value(name: str, value: Any, default: Any, meta: Mapping[str, Any]) -> Any:
    """Return ``value`` coerced to the type of ``default``, or raise ConfigError."""
    want = type(default)
    if want is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} = {value!r}: expected true or false")
    elif want is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(f"{name} = {value!r}: expected a whole number, {_allowed(meta)}")
    elif want is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} = {value!r}: expected a number, {_allowed(meta)}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{name} = {value!r}: expected a finite number, {_allowed(meta)}")
    elif want is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} = {value!r}: expected text, {_allowed(meta)}")
    elif want is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name} = {value!r}: expected a list")
        value = tuple(value)
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{name} = {value!r} is not allowed: {_allowed(meta)}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        bad_lo = lo is not None and (value <= lo if meta.get("lo_open") else value < lo)
        bad_hi = hi is not None and (value >= hi if meta.get("hi_open") else value > hi)
        if bad_lo or bad_hi:
            raise ConfigError(f"{name} = {value!r} is out of range: allowed {_allowed(meta)}")
    return value


def validate(obj: Any, prefix: str = "") -> None:
    """Check every field of a section (recursively); raise ConfigError naming the first bad one."""
    for f in dataclasses.fields(obj):
        name = f"{prefix}{f.name}"
        value = getattr(obj, f.name)
        if f.metadata.get("section"):
            validate(value, prefix=name + ".")
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        _check_value(name, value, default, f.metadata)
    check = getattr(obj, "check", None)
    if callable(check):
        check()  # cross-field rules of the section; raises ConfigError


def update(obj: Any, values: Mapping[str, Any], prefix: str = "") -> Any:
    """Return a copy of section ``obj`` with ``values`` (a nested mapping, as from TOML) applied.

    Unknown keys are refused with a message listing the known ones; values are validated.
    """
    known = {f.name: f for f in dataclasses.fields(obj)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if key not in known:
            raise ConfigError(
                f"unknown configuration key {name!r}; known keys here: {', '.join(sorted(known))}"
            )
        f = known[key]
        if f.metadata.get("section"):
            if not isinstance(value, Mapping):
                raise ConfigError(f"{name} must be a table of settings, not {value!r}")
            changes[key] = update(getattr(obj, key), value, prefix=name + ".")
        else:
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            changes[key] = _check_value(name, value, default, f.metadata)
    new = dataclasses.replace(obj, **changes)
    return new


def set_dotted(obj: Any, dotted: str, value: Any) -> Any:
    """Return a copy of ``obj`` with the field at ``a.b.c`` set to ``value`` (validated)."""
    nested: dict[str, Any] = {}
    cur = nested
    parts = dotted.split(".")
    for p in parts[:-1]:
        cur = cur.setdefault(p, {})
    cur[parts[-1]] = value
    return update(obj, nested)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning a missing file or a syntax error into a ConfigError."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"configuration file {str(p)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"configuration file {str(p)!r} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:  # TOML is UTF-8 by its specification
        raise ConfigError(f"configuration file {str(p)!r} is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} "
                          f"at offset {exc.start}); TOML files must be UTF-8") from None
    except OSError as exc:
        raise ConfigError(f"cannot read configuration file {str(p)!r}: {exc.strerror}") from None


def to_dict(obj: Any) -> dict[str, Any]:
    """The section as plain data (for ``summary.json``): tuples become lists."""
    return dataclasses.asdict(obj)


def describe(obj: Any, prefix: str = "") -> list[str]:
    """One line per field: ``name = default  (allowed) [unit] description`` (for ``--help``)."""
    lines: list[str] = []
    for f in dataclasses.fields(obj):
        name = f"{prefix}{f.name}"
        value = getattr(obj, f.name)
        if f.metadata.get("section"):
            lines += describe(value, prefix=name + ".")
        else:
            lines.append(f"{name} = {value!r}  ({_allowed(f.metadata)}) {f.metadata.get('doc', '')}")
    return lines
