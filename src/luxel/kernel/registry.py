"""Plugin registries: tags, parameter rows by name, and the kernels' dispatch.

A family of plugins (materials, lights, textures) is a :class:`Registry`. A plugin is one
module that registers itself with one call::

    MATERIALS.register("diffuse", Diffuse, layout=LAYOUT, eval=diffuse_eval, ...)

The registry assigns the plugin its integer tag (or checks the one asked for is free),
keeps its :class:`Layout` (the offsets of its parameters in its row of the family's flat
parameter table, by name, and which of them may be textured), and builds the family's
dispatch functions: for each kernel slot (``eval``, ``pdf``, ``sample``, ...) one
``if tag == ...`` chain over every plugin that provides it, generated when a kernel that
calls it is compiled. Nobody else writes an ``if tag ==`` chain or a column number into
a plugin's row.

Why the dispatch is generated while typing, and what keeps caches right
    Numba freezes a kernel's callees when it compiles it, and its disk cache keys a
    kernel only by its own source and argument types. A chain written out by hand would
    have to be edited for every new plugin, and a plugin registered from outside luxel
    (a test's toy material) would be invisible to kernels compiled or cached before it.
    So the compiled scene carries a :class:`PluginSet`, a value whose Numba type names
    the registries' :func:`fingerprint` (every plugin's family, name, tag and the hash
    of its module's source). Every kernel takes the scene, so the fingerprint is part of
    every kernel's signature: registering a plugin makes the next compiled scene a new
    type, which Numba compiles afresh (in memory and in its disk cache), and the
    generated chain then includes the new plugin. Unchanged registries hit the cache.

Without the JIT (``NUMBA_DISABLE_JIT=1``) the dispatch functions are table look-ups by
tag; the chain is what Numba compiles.
"""

from __future__ import annotations

import hashlib
import inspect
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import MISSING, dataclass, field
from dataclasses import fields as dataclass_fields
from typing import Any

import numba
import numpy as np
from numba.core import types
from numba.core.errors import TypingError
from numba.extending import (
    NativeValue,
    box,
    models,
    register_model,
    typeof_impl,
    unbox,
)

from luxel.errors import LuxelError

__all__ = [
    "Layout",
    "Param",
    "Plugin",
    "PluginSet",
    "PluginSetType",
    "Registry",
    "current_plugins",
    "fingerprint",
]


# ---- Parameter rows -------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """One named parameter in a plugin's row.

    Attributes
    ----------
    name : str
        As the scene formats spell it (``"reflectance"``, ``"alpha_x"``).
    offset : int
        First cell in the row.
    size : int
        Cells: 1 for a number, 3 for an RGB colour (or more for a matrix).
    texturable : bool
        Whether a texture may give its value per hit (the surface step evaluates it).
    """

    name: str
    offset: int
    size: int = 1
    texturable: bool = False


class Layout:
    """The named parameters of a plugin's row of ``width`` cells.

    Checks that every parameter fits in the row and that none overlap, so a plugin's
    module constants (``ETA = 3``) cannot silently collide.
    """

    def __init__(self, width: int, params: Sequence[Param] = ()) -> None:
        self.width = width
        self._params = {p.name: p for p in params}
        if len(self._params) != len(params):
            raise ValueError("two parameters of a layout share a name")
        used: dict[int, str] = {}
        for p in params:
            if p.size < 1 or p.texturable and p.size not in (1, 3):
                raise ValueError(
                    f"parameter {p.name!r}: size must be >= 1 (1 or 3 if texturable)"
                )
            if p.offset < 0 or p.offset + p.size > width:
                raise ValueError(f"parameter {p.name!r} does not fit a row of {width}")
            for cell in range(p.offset, p.offset + p.size):
                if cell in used:
                    raise ValueError(
                        f"parameters {used[cell]!r} and {p.name!r} share cell {cell}"
                    )
                used[cell] = p.name

    def __getitem__(self, name: str) -> Param:
        return self._params[name]

    def __contains__(self, name: object) -> bool:
        return name in self._params

    def __iter__(self) -> Iterator[Param]:
        return iter(self._params.values())

    def __len__(self) -> int:
        return len(self._params)

    def offset(self, name: str) -> int:
        """Where parameter ``name`` starts in the row."""
        return self._params[name].offset

    def pack(self, **values: Any) -> np.ndarray:
        """The row, ``(width,) float64``: each named parameter's value at its offset
        (a number, or ``size`` numbers), every other cell 0.

        Raises
        ------
        KeyError
            A name the layout does not have.
        ValueError
            A value of the wrong size.
        """
        row = np.zeros(self.width)
        for name, value in values.items():
            if name not in self._params:
                raise KeyError(f"the layout has no parameter {name!r}")
            p = self._params[name]
            cells = np.asarray(value, np.float64).reshape(-1)
            if cells.size != p.size:
                raise ValueError(
                    f"parameter {name!r} takes {p.size} number(s), got {cells.size}"
                )
            row[p.offset : p.offset + p.size] = cells
        return row

    @property
    def texturable(self) -> tuple[Param, ...]:
        """The parameters a texture may give."""
        return tuple(p for p in self._params.values() if p.texturable)

    def __repr__(self) -> str:
        inner = ", ".join(f"{p.name}@{p.offset}" for p in self)
        return f"Layout({self.width}: {inner})"


# ---- Plugins and registries ----------------------------------------------------------


@dataclass(frozen=True)
class Plugin:
    """One registered plugin.

    Attributes
    ----------
    name : str
        Its type name in scene files.
    tag : int
        The integer the kernels dispatch on.
    cls : type
        The Python class (validation, defaults, ``params()``).
    layout : Layout
        Its row, by name.
    kernels : dict of str to function
        Device functions for the family's kernel slots.
    traits : dict
        Family-specific facts the kernels or importers ask about (e.g. a light's role).
    module : str
        Where it was defined (for messages and the fingerprint).
    """

    name: str
    tag: int
    cls: type
    layout: Layout
    kernels: dict[str, Callable[..., Any]] = field(default_factory=dict)
    traits: dict[str, Any] = field(default_factory=dict)
    module: str = ""


_REGISTRIES: list[Registry] = []
_generation = 0  # bumped by every registration, to refresh current_plugins()


class Registry:
    """A family of plugins dispatched by tag (module docstring).

    Parameters
    ----------
    family : str
        ``"material"``, ``"light"``, ... (messages and the fingerprint).
    width : int
        Cells in one row of the family's parameter table.
    slots : sequence of str
        The kernel slots a plugin may provide.
    required : sequence of str
        The slots every plugin must provide.
    """

    def __init__(
        self,
        family: str,
        *,
        width: int,
        slots: Sequence[str],
        required: Sequence[str] = (),
    ) -> None:
        self.family = family
        self.width = width
        self.slots = tuple(slots)
        self.required = tuple(required)
        self._by_name: dict[str, Plugin] = {}
        self._by_tag: dict[int, Plugin] = {}
        self._by_class: dict[type, Plugin] = {}
        _REGISTRIES.append(self)

    # ---- Registration ----------------------------------------------------------------

    def register(
        self,
        name: str,
        cls: type,
        *,
        layout: Layout,
        tag: int | None = None,
        traits: dict[str, Any] | None = None,
        **kernels: Callable[..., Any],
    ) -> Plugin:
        """Add a plugin; returns it (its ``tag`` is what the kernels see).

        Raises
        ------
        ValueError
            A name, tag or class registered already, an unknown or missing kernel slot,
            or a layout for another row width.
        """
        global _generation
        if name in self._by_name:
            raise ValueError(f"{self.family} {name!r} is registered already")
        if cls in self._by_class:
            raise ValueError(f"{cls.__name__} is registered already")
        if tag is None:
            tag = max(self._by_tag, default=-1) + 1
        elif tag in self._by_tag:
            other = self._by_tag[tag].name
            raise ValueError(f"{self.family} tag {tag} is taken by {other!r}")
        if tag < 0:
            raise ValueError(f"{self.family} tags are non-negative, got {tag}")
        unknown = sorted(set(kernels) - set(self.slots))
        if unknown:
            raise ValueError(f"unknown {self.family} kernel slots: {', '.join(unknown)}")
        missing = [s for s in self.required if s not in kernels]
        if missing:
            raise ValueError(f"{self.family} {name!r} lacks kernels {', '.join(missing)}")
        if layout.width != self.width:
            raise ValueError(f"{self.family} rows are {self.width} wide")
        plugin = Plugin(
            name=name, tag=tag, cls=cls, layout=layout, kernels=dict(kernels),
            traits=dict(traits or {}), module=getattr(cls, "__module__", ""),
        )  # fmt: skip
        self._by_name[name] = plugin
        self._by_tag[tag] = plugin
        self._by_class[cls] = plugin
        _generation += 1
        return plugin

    def unregister(self, name: str) -> None:
        """Remove plugin ``name`` (a test's toy plugin, when its test is done)."""
        global _generation
        plugin = self._by_name.pop(name)
        del self._by_tag[plugin.tag]
        del self._by_class[plugin.cls]
        _generation += 1

    # ---- Look-up ---------------------------------------------------------------------

    def __getitem__(self, name: str) -> Plugin:
        return self._by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self) -> Iterator[Plugin]:
        return iter(self._by_name.values())

    def __len__(self) -> int:
        return len(self._by_name)

    def names(self) -> list[str]:
        return list(self._by_name)

    def by_tag(self, tag: int) -> Plugin:
        return self._by_tag[int(tag)]

    def of(self, obj_or_cls: Any) -> Plugin:
        """The plugin of a Python object (or class)."""
        cls = obj_or_cls if isinstance(obj_or_cls, type) else type(obj_or_cls)
        try:
            return self._by_class[cls]
        except KeyError:
            raise LuxelError(f"unknown {self.family} type {cls.__name__}") from None

    def make(
        self,
        name: str,
        fields: Mapping[str, Any],
        *,
        names: Sequence[str] | None = None,
        file: Any = None,
        element: str | None = None,
    ) -> Any:
        """A plugin's Python object built from a scene file's values: ``cls(**fields)``
        with lists as tuples, after checking the type name and the keys.

        Parameters
        ----------
        name : str
            The plugin's type name.
        fields : mapping of str to value
            Its keys (``"type"`` excluded); the class validates the values.
        names : sequence of str, optional
            The type names a scene file may use here (default: every plugin's).
        file, element : optional
            Where the values come from, for error messages.

        Raises
        ------
        LuxelError
            An unknown type or key (the valid ones are listed), or the class's own
            one-line complaint about a value.
        """
        allowed = list(self._by_name) if names is None else list(names)
        if name not in allowed:
            raise LuxelError(
                f"unknown {self.family} type {name!r}; valid types: {', '.join(allowed)}",
                file=file,
                element=element,
            )
        cls = self._by_name[name].cls
        valid = [f.name for f in dataclass_fields(cls)]
        unknown = sorted(set(fields) - set(valid))
        if unknown:
            raise LuxelError(
                f"unknown key{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(repr(k) for k in unknown)} for {self.family} type "
                f"{name!r}; valid keys: {', '.join(valid)}",
                file=file,
                element=element,
            )
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
        try:
            return cls(**values)
        except LuxelError as err:
            where = ", ".join(e for e in (element, err.element) if e) or None
            raise LuxelError(err.problem, file=file, element=where) from None
        except TypeError as err:  # a required key is missing
            missing = [
                f.name
                for f in dataclass_fields(cls)
                if f.name not in values
                and f.default is MISSING
                and f.default_factory is MISSING
                and f.init
            ]
            if not missing:
                raise
            raise LuxelError(
                f"{self.family} type {name!r} needs "
                f"{', '.join(repr(k) for k in missing)}",
                file=file,
                element=element,
            ) from err

    def classes(self) -> dict[str, type]:
        """Type name -> class, in registration order."""
        return {p.name: p.cls for p in self}

    def tags_with(self, trait: str, value: Any = True) -> tuple[int, ...]:
        """The tags of the plugins whose ``traits[trait] == value``."""
        return tuple(p.tag for p in self if p.traits.get(trait) == value)

    # ---- Dispatch --------------------------------------------------------------------

    def kernel(self, tag: int, slot: str) -> Callable[..., Any] | None:
        """The device function of ``slot`` for ``tag`` (``None`` if it has none)."""
        plugin = self._by_tag.get(int(tag))
        return None if plugin is None else plugin.kernels.get(slot)

    def dispatch_impl(
        self,
        slot: str,
        signature: str,
        tag: str,
        call: str,
        default: str,
        token: types.Type,
        *,
        only: Callable[[Plugin], bool] | None = None,
        env: dict[str, Any] | None = None,
        prelude: Sequence[str] = (),
    ) -> Callable[..., Any]:
        """A Python function holding the ``if tag == ...`` chain of ``slot``, for an
        ``@overload`` to return while Numba types a kernel.

        Parameters
        ----------
        slot : str
            The kernel slot called in each branch.
        signature : str
            The dispatch function's parameters, e.g. ``"bsdf, wo, wi"``.
        tag : str
            Expression of those parameters that gives the tag (``"bsdf.tag"``).
        call : str
            The arguments of each plugin's kernel (``"bsdf.params, wo, wi"``).
        default : str
            Returned for a tag no plugin has (an expression).
        token : PluginSetType
            The kernel's plugin-set type: its fingerprint must be the registries' own.
        only : callable, optional
            Restricts the chain to the plugins it accepts.
        env : dict, optional
            Names the default expression uses (``{"math": math}``).
        prelude : sequence of str
            Statements run before the tag is read (a guard, a local).
        """
        check_token(token)
        used = self.used_by(token)
        names: dict[str, Any] = dict(env or {})
        lines = [f"def dispatch({signature}):"]
        lines += [f"    {line}" for line in prelude]
        lines.append(f"    tag = {tag}")
        for plugin in used:
            fn = plugin.kernels.get(slot)
            if fn is None or (only is not None and not only(plugin)):
                continue
            names[f"_{plugin.tag}"] = fn
            lines.append(f"    if tag == {plugin.tag}:")
            lines.append(f"        return _{plugin.tag}({call})")
        lines.append(f"    return {default}")
        where = f"<luxel {self.family} dispatch {slot}>"
        exec(compile("\n".join(lines) + "\n", where, "exec"), names)
        return names["dispatch"]

    def used_by(self, token: Any) -> list[Plugin]:
        """The plugins of this family that a kernel typed with ``token`` (a
        :class:`PluginSetType`) must dispatch to: those its scene uses, or all."""
        tags = token.tags(self.family) if isinstance(token, PluginSetType) else None
        if tags is None:
            return list(self)
        return [p for p in self if p.tag in tags]

    def part(self) -> str:
        """This registry's share of the fingerprint."""
        h = hashlib.sha256(self.family.encode())
        for p in sorted(self, key=lambda p: p.tag):
            h.update(f"|{p.tag}:{p.name}:{p.module}:{sorted(p.kernels)}".encode())
            h.update(_module_digest(p.module).encode())
        return h.hexdigest()


def _module_digest(module: str) -> str:
    """SHA-256 of a module's source (``""`` when it has no file)."""
    mod = sys.modules.get(module)
    try:
        path = inspect.getsourcefile(mod) if mod is not None else None
    except TypeError:
        path = None
    if not path:
        return ""
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


# ---- The plugin-set token ------------------------------------------------------------


#: ``((family, (tag, ...)), ...)``: the plugins of some families a scene uses, sorted.
Used = tuple[tuple[str, tuple[int, ...]], ...]


class PluginSet:
    """The registries' state, as a value a compiled scene carries (module docstring).

    It holds no data at run time; its Numba type (:class:`PluginSetType`) carries the
    fingerprint, so kernels compiled for other registries are other specialisations.

    ``used`` optionally narrows families to the plugins a scene uses (:meth:`only`):
    the dispatch chains of those families then hold only their branches, so a scene
    of Lambertian surfaces does not compile every BSDF luxel has. Each distinct set is
    its own specialisation, compiled (and cached on disk) once.
    """

    __slots__ = ("fingerprint", "used")

    def __init__(self, fingerprint: str, used: Used = ()) -> None:
        self.fingerprint = fingerprint
        self.used = used

    def only(self, **families: Any) -> PluginSet:
        """This set narrowed to the given tags per family (``material={0, 3}``)."""
        used = dict(self.used)
        for family, tags in families.items():
            used[family] = tuple(sorted({int(t) for t in tags}))
        return PluginSet(self.fingerprint, tuple(sorted(used.items())))

    def __repr__(self) -> str:
        return f"PluginSet({_type_name(self.fingerprint, self.used)})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, PluginSet)
            and other.fingerprint == self.fingerprint
            and other.used == self.used
        )

    def __hash__(self) -> int:
        return hash((self.fingerprint, self.used))

    def __reduce__(self):
        return (PluginSet, (self.fingerprint, self.used))


def _type_name(fingerprint: str, used: Used) -> str:
    parts = [fingerprint] + [f"{f}={','.join(map(str, t))}" for f, t in used]
    return ";".join(parts)


class PluginSetType(types.Type):
    """Numba type of a :class:`PluginSet`: one per fingerprint and used set."""

    def __init__(self, fingerprint: str, used: Used = ()) -> None:
        self.fingerprint = fingerprint
        self.used = used
        super().__init__(name=f"PluginSet({_type_name(fingerprint, used)})")

    def tags(self, family: str) -> tuple[int, ...] | None:
        """The tags of ``family`` the scene uses, or None for all of them."""
        return dict(self.used).get(family)


@typeof_impl.register(PluginSet)
def _typeof_plugin_set(val, c):
    return PluginSetType(val.fingerprint, val.used)


@register_model(PluginSetType)
class _PluginSetModel(models.OpaqueModel):
    """No data: a null pointer that no kernel reads and nothing reference-counts."""


@unbox(PluginSetType)
def _unbox_plugin_set(typ, obj, c):
    return NativeValue(c.context.get_constant_null(typ))


@box(PluginSetType)
def _box_plugin_set(typ, val, c):
    value = PluginSet(typ.fingerprint, typ.used)
    return c.pyapi.unserialize(c.pyapi.serialize_object(value))


_current: tuple[int, PluginSet] | None = None


def fingerprint() -> str:
    """Hash of every registry: each plugin's family, name, tag, kernels and source."""
    h = hashlib.sha256()
    for registry in _REGISTRIES:
        h.update(registry.part().encode())
    return h.hexdigest()[:16]


def current_plugins() -> PluginSet:
    """The :class:`PluginSet` of the registries as they are now."""
    global _current
    if _current is None or _current[0] != _generation:
        _current = (_generation, PluginSet(fingerprint()))
    return _current[1]


def check_token(token: Any) -> None:
    """Refuse to generate dispatch for a scene compiled with other registries."""
    if numba.config.DISABLE_JIT:
        return
    if not isinstance(token, PluginSetType):
        raise TypingError(f"expected a PluginSet, got {token}")
    now = current_plugins().fingerprint
    if token.fingerprint != now:
        raise TypingError(
            f"the scene was compiled with plugins {token.fingerprint}, the registries "
            f"are now {now}: compile the scene again after registering plugins"
        )
