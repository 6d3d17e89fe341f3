"""Scene registry: each scene registers a parameter dataclass, a builder and optional error norms.

A scene module calls ``register(SceneEntry(...))`` at import; ``get(name)`` and ``names()`` look them
up. ``parse_overrides`` turns CLI ``key=value`` strings into typed parameter values, naming any
unknown key or bad value.
"""

import dataclasses
import importlib
import types
from dataclasses import dataclass
from typing import Callable

_REGISTRY = {}
_MODULES = ("shock_tube", "periodic_box", "drop_impact", "acoustic_wave", "shear_layer", "elastic_piston", "elastic_pulse", "rotating_cylinder", "channel_flow", "dam_break", "cylinder_array", "tin_jets", "shaped_charge", "falling_sphere")


@dataclass(frozen=True)
class SceneEntry:
    """name; params: dataclass type of the scene's parameters; build(params) -> Scene;
    errors(sim, params) -> {norm name: value} against the exact or reference solution (or None);
    check(sim, params) raises AssertionError if the final state is unphysical (smoke tests);
    description: one line; profiles(sim, params) -> {field: (x, numerical, x_exact, exact)} 1D profiles
    against the exact solution for the verification plots (or None)."""

    name: str
    params: type
    build: Callable
    errors: Callable | None = None
    check: Callable | None = None
    description: str = ""
    profiles: Callable | None = None


def register(entry: SceneEntry) -> SceneEntry:
    _REGISTRY[entry.name] = entry
    return entry


def _load():
    for mod in _MODULES:
        importlib.import_module(f"{__name__}.{mod}")


def names() -> list:
    _load()
    return sorted(_REGISTRY)


def get(name: str) -> SceneEntry:
    _load()
    if name not in _REGISTRY:
        raise ValueError(f"unknown scene {name!r}; scenes: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def _convert(text: str, typ, key: str):
    try:
        if typ is bool:
            if text.lower() in ("1", "true", "yes", "on"):
                return True
            if text.lower() in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if typ is int:
            return int(text)
        if typ is float:
            return float(text)
        return text
    except ValueError:
        raise ValueError(f"parameter {key!r} expects {typ.__name__}, got {text!r}") from None


def parse_overrides(params_cls: type, items, what: str = "this scene") -> dict:
    """Parse ``['key=value', ...]`` against the fields of ``params_cls`` (a dataclass: a scene's parameters, or
    ``SolverConfig``); ``what`` names it in the error for an unknown key."""
    fields = {f.name: f for f in dataclasses.fields(params_cls)}
    out = {}
    for item in items or ():
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if key not in fields:
            raise ValueError(f"unknown parameter {key!r} for {what}; parameters: {', '.join(fields)}")
        typ = fields[key].type
        typ = {"float": float, "int": int, "bool": bool, "str": str}.get(typ, typ) if isinstance(typ, str) else typ
        if isinstance(typ, types.UnionType):  # 'float | None' (SolverConfig.eta_num_k): the value's type
            typ = next(a for a in typ.__args__ if a is not type(None))
        out[key] = _convert(text.strip(), typ, key)
    return out


def make_params(entry: SceneEntry, overrides: dict):
    """The scene's parameter dataclass with ``overrides`` applied (its own validation runs)."""
    return entry.params(**overrides)
