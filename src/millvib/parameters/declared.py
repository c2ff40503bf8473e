"""Every parameter's declaration read from its field: key, meaning, unit, kind, bounds and
default (:class:`Declared`), for the config docs, sweep axes, identify's and the
calibration's ranges. The sections register their classes here (:func:`register`)."""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, TypeAdapter, ValidationError

from millvib.errors import (
    MillvibError,
    format_validation_error,
    is_int,
    is_real,
)

_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


@dataclasses.dataclass(frozen=True)
class Declared:
    """One parameter as its field declares it: ``key`` (``section.field``; the section is
    ``""`` for a field of :class:`Parameters` itself, ``settings`` for
    :class:`SolverSettings`), meaning, unit, kind, bounds (``lo``/``hi``, None for none;
    ``*_open`` for a strict bound), whether it may be left unset, the allowed texts of a
    choice, and the default."""

    key: str
    section: str
    name: str
    owner: type
    description: str
    unit: str
    kind: Literal["integer", "number", "text"]
    lo: float | None
    hi: float | None
    lo_open: bool
    hi_open: bool
    optional: bool
    choices: tuple[str, ...]
    default: Any

    def bounds(self) -> list[str]:
        """The bounds as text, e.g. ``[">= 0", "< 45"]``."""
        out = []
        if self.lo is not None:
            out.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            out.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return out

    def allowed(self) -> str:
        """What a value may be, in words: ``finite number >= 0, < 45``."""
        if self.choices:
            return " or ".join(f'"{v}"' for v in self.choices)
        if self.kind == "text":
            return "text" + (", or not set" if self.optional else "")
        text = ("integer" if self.kind == "integer" else "finite number") + (
            " " + ", ".join(self.bounds()) if self.bounds() else "")
        return text + (", or not set" if self.optional else "")

    def admits(self, value: float) -> bool:
        """Whether the number ``value`` lies within the bounds."""
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return not (self.hi is not None and (value >= self.hi if self.hi_open
                                             else value > self.hi))

    def check_range(self, lo: float, hi: float, what: str) -> None:
        """Refuse a range [lo, hi] (``what`` names it) that leaves the bounds."""
        if not (self.admits(lo) and self.admits(hi)):
            raise MillvibError(f"{what} {self.name} = {lo:g}:{hi:g}: outside the declared "
                               f"range of {self.key} ({self.allowed()})", key=self.name)

    def coerce(self, value: object) -> object:
        """A number as the field's type: a float for a number, an int for an integer (an
        integral float accepted); anything else is left to the validation."""
        if self.kind == "integer" and is_int(value):
            return int(value)  # type: ignore[call-overload]
        if self.kind == "integer" and is_real(value) and float(value).is_integer():  # type: ignore[arg-type]
            return int(float(value))  # type: ignore[arg-type]
        if self.kind == "number" and is_real(value):
            return float(value)  # type: ignore[arg-type]
        return value

    def check(self, value: object, key: str | None = None) -> object:
        """``value`` (coerced) validated against this field alone; a one-line
        :class:`MillvibError` naming ``key`` (default the field's name) otherwise."""
        key = self.name if key is None else key
        value = self.coerce(value)
        try:
            return _adapter(self.owner, self.name).validate_python(value)
        except ValidationError as exc:
            raise MillvibError(format_validation_error(exc, prefix=key), key=key) from None


@functools.cache
def _adapter(owner: type, name: str) -> TypeAdapter[Any]:
    info = owner.__pydantic_fields__[name]  # type: ignore[attr-defined]
    return TypeAdapter(Annotated[info.annotation, *info.metadata],  # type: ignore[arg-type]
                       config=ConfigDict(strict=True, allow_inf_nan=False))


def _declare_field(section: str, owner: type, name: str) -> Declared:
    info = owner.__pydantic_fields__[name]  # type: ignore[attr-defined]
    ann = info.annotation
    union = typing.get_origin(ann) in (typing.Union, types.UnionType)
    args = typing.get_args(ann) if union else ()
    optional = type(None) in args
    metas = list(info.metadata)
    core = ann
    for arg in args:
        metas += list(getattr(arg, "metadata", []))
        for inner in typing.get_args(arg)[1:]:
            metas += list(getattr(inner, "metadata", []))
        if arg is not type(None):
            core = typing.get_args(arg)[0] if typing.get_origin(arg) is Annotated else arg
    bounds: dict[str, float] = {}
    for m in metas:
        for attr, _ in _BOUNDS:
            if getattr(m, attr, None) is not None:
                bounds[attr] = float(getattr(m, attr))
    choices = tuple(typing.get_args(core)) if typing.get_origin(core) is Literal else ()
    kind: Literal["integer", "number", "text"] = (
        "integer" if core is int else "number" if core is float else "text")
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    return Declared(
        key=f"{section}.{name}" if section else name, section=section, name=name, owner=owner,
        description=info.description or "", unit=str(extra.get("unit", "")), kind=kind,
        lo=bounds.get("gt", bounds.get("ge")), hi=bounds.get("lt", bounds.get("le")),
        lo_open="gt" in bounds, hi_open="lt" in bounds, optional=optional, choices=choices,
        default=info.default)


#: The classes whose fields are declared, with their section: the parameter sections
#: (``mill``, ...), ``""`` for :class:`~millvib.parameters.Parameters` itself and
#: ``settings`` for :class:`~millvib.parameters.SolverSettings` (:func:`register`).
_OWNERS: list[tuple[str, type]] = []


def register(section: str, owner: type) -> None:
    """Declare the fields of ``owner`` under ``section`` (the sections and the solver
    settings register their classes when they are defined)."""
    _OWNERS.append((section, owner))
    declarations.cache_clear()
    _by_name.cache_clear()


@functools.cache
def declarations() -> dict[str, Declared]:
    """Every declared parameter by key: the fields of the parameter sections
    (``bearing.rollers``), of :class:`~millvib.parameters.Parameters` itself
    (``formulation``) and of :class:`~millvib.parameters.SolverSettings`
    (``settings.dt_s``), in declaration order."""
    sections = {section for section, _ in _OWNERS if section not in ("", "settings")}
    out: dict[str, Declared] = {}
    for section, owner in _OWNERS:
        for name in owner.__pydantic_fields__:  # type: ignore[attr-defined]
            if section == "" and name in sections:
                continue
            d = _declare_field(section, owner, name)
            out[d.key] = d
    return out


@functools.cache
def _by_name() -> dict[str, tuple[Declared, ...]]:
    out: dict[str, tuple[Declared, ...]] = {}
    for d in declarations().values():
        out[d.name] = (*out.get(d.name, ()), d)
    return out


def declared(key: str) -> Declared:
    """The declaration of ``key``: ``section.field``, ``run.field`` (a config key: the
    operating point, ``formulation`` or a solver setting) or a field name only one section
    has. A :class:`MillvibError` naming the key for anything else."""
    table = declarations()
    if key in table:
        return table[key]
    section, _, name = key.rpartition(".")
    if section == "run":
        for candidate in (f"operation.{name}", name, f"settings.{name}"):
            if candidate in table:
                return table[candidate]
    elif not section:
        found = _by_name().get(name, ())
        if len(found) == 1:
            return found[0]
    raise MillvibError(f"{key}: unknown parameter; allowed: {', '.join(table)}", key=key)


__all__ = ["Declared", "declarations", "declared", "register"]
