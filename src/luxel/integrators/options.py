"""Integrator options, declared once: name, type, default, help and validity rule.

Each integrator module declares its options as one :class:`Options` built from
:class:`Option` entries::

    OPTIONS = Options(
        Option("max_depth", int, -1, "longest path in segments", check=DEPTH_LIMIT,
               encode=encode_depth_limit),  # or depth_limit("max_depth", "...")
        Option("rr_depth", int, 5, "segments before Russian roulette", check=at_least(1)),
        integrator="path",
    )
    MAX_DEPTH = OPTIONS.offset("max_depth")
    RR_DEPTH = OPTIONS.offset("rr_depth")

Everything else is derived from that declaration: the defaults, the validation (one-line
:class:`~luxel.errors.LuxelError` messages that name the integrator and the option), the
kernel's option row (``OPTIONS.row(...)``, a float64 array with option ``k`` at offset
``k`` in declaration order) and the help text (:meth:`Options.help`). The module-level
offsets are plain ints, so a jitted ``li`` that reads ``opts[MAX_DEPTH]`` sees a
compile-time constant, exactly as it saw the literal ``opts[0]``.

How a value is stored in the row: a bool as 1.0 / 0.0, an int or float as itself, a
:class:`Choice` as its integer code, and an option with ``encode`` as that function
says (``max_depth``'s -1 becomes ``NO_LIMIT``).
"""

from __future__ import annotations

import builtins
import math
import numbers
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from luxel.errors import LuxelError

__all__ = [
    "Option",
    "Options",
    "Choice",
    "Check",
    "Constraint",
    "at_least",
    "above",
    "within",
    "power_of_two",
    "ordered",
    "DEPTH_LIMIT",
    "NO_LIMIT",
    "encode_depth_limit",
    "depth_limit",
    "DEPTH_PANEL",
    "ROW_LENGTH",
]

#: Shortest option row. Rows have always been at least this long, and checkpoints hash
#: the row (irradiance-cache files store it), so a shorter one would change them.
ROW_LENGTH = 8
#: What ``max_depth = -1`` (no limit) is stored as: larger than any path a kernel traces.
NO_LIMIT = 2**31 - 1


class Choice:
    """The type of an option that is one of a few strings, stored as an integer code.

    Parameters
    ----------
    *names : str
        The choices, coded 0, 1, 2, ... in this order.
    **codes : int
        Or choices with explicit codes (when the kernel's constants live elsewhere).
    """

    def __init__(self, *names: str, **codes: int) -> None:
        if names and codes:
            raise TypeError("give the choices as names or as name=code, not both")
        self.codes: dict[str, int] = (
            dict(codes) if codes else {n: i for i, n in enumerate(names)}
        )
        if not self.codes:
            raise TypeError("a Choice needs at least one choice")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.codes)

    def __repr__(self) -> str:
        return f"Choice({', '.join(map(repr, self.codes))})"

    def __str__(self) -> str:
        return " | ".join(self.codes)


@dataclass(frozen=True)
class Check:
    """A validity rule of one option: a predicate and how it reads after "must be".

    Attributes
    ----------
    test : callable
        ``test(value) -> bool``, given the value already converted to the option's type.
    text : str
        The rule in words, e.g. ``">= 1"``: messages say "``name`` must be ``text``".
    """

    test: Callable[[Any], bool]
    text: str


def at_least(lo: float, note: str = "") -> Check:
    """``value >= lo``; ``note`` says what the bound means (shown in parentheses)."""
    return Check(lambda v: v >= lo, f">= {lo:g}" + (f" ({note})" if note else ""))


def above(lo: float) -> Check:
    """``value > lo``."""
    return Check(lambda v: v > lo, f"> {lo:g}")


def within(
    lo: float, hi: float, *, open_lo: bool = False, open_hi: bool = False
) -> Check:
    """``lo <= value <= hi``, either end optionally open."""

    def test(v: Any) -> bool:
        return (lo < v if open_lo else lo <= v) and (v < hi if open_hi else v <= hi)

    text = f"in {'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"
    return Check(test, text)


def power_of_two() -> Check:
    """A power of two (1, 2, 4, ...)."""
    return Check(lambda v: v >= 1 and v & (v - 1) == 0, "a power of two >= 1")


#: ``max_depth`` (Mitsuba convention): -1 for no limit or a length of at least 1.
DEPTH_LIMIT = Check(lambda v: v == -1 or v >= 1, "-1 (no limit) or >= 1")


def encode_depth_limit(max_depth: int) -> float:
    """``max_depth`` as the kernels read it: -1 (no limit) becomes ``NO_LIMIT``."""
    return float(max_depth if max_depth > 0 else NO_LIMIT)


@dataclass(frozen=True)
class Constraint:
    """A rule relating several options of one integrator (checked after each one's own).

    Attributes
    ----------
    names : tuple of str
        The options it relates; ``test`` gets their values in this order.
    test : callable
    text : str
        The rule in words, e.g. ``"min_px <= max_px"``.
    """

    names: tuple[str, ...]
    test: Callable[..., bool]
    text: str


def ordered(lo: str, hi: str) -> Constraint:
    """Option ``lo``'s value is at most option ``hi``'s."""
    return Constraint((lo, hi), lambda a, b: a <= b, f"{lo} <= {hi}")


@dataclass(frozen=True)
class Option:
    """One integrator option.

    Attributes
    ----------
    name : str
    type : int, float, bool or Choice
    default : object
        Must pass ``check`` (the tests insist).
    help : str
        One line for ``luxel render --help`` (``luxel.integrators.options_help``); the
        integrator's module docstring holds the full story.
    check : Check, optional
        The validity rule beyond the type.
    encode : callable, optional
        ``encode(value) -> float`` when the row holds something other than the value.
    panel : (lo, hi), optional
        The slider range of an int or float option in ``luxel view``'s panel; a numeric
        option without one is not shown there (bools and choices always are).
    """

    name: str
    type: builtins.type | Choice
    default: Any
    help: str
    check: Check | None = None
    encode: Callable[[Any], float] | None = None
    panel: tuple[float, float] | None = None

    @property
    def in_panel(self) -> bool:
        """Whether ``luxel view``'s panel shows this option."""
        return self.type is bool or isinstance(self.type, Choice) or bool(self.panel)

    @property
    def is_depth_limit(self) -> bool:
        """An option made by :func:`depth_limit` (-1 = no limit)."""
        return self.check is DEPTH_LIMIT

    @property
    def type_name(self) -> str:
        """``"int"``, ``"float"``, ``"bool"`` or the choices (``"ward | tabellion"``)."""
        return str(self.type) if isinstance(self.type, Choice) else self.type.__name__

    def convert(self, value: Any) -> Any:
        """``value`` as this option's type: ints are accepted for floats (and 0 / 1
        for bools, as ``--option raw=1`` has always worked).

        Raises
        ------
        TypeError
            ``"samples must be an int, got 'x'"``: the value is of another kind.
        ValueError
            A choice that is not one of the names.
        """
        kind = self.type
        if isinstance(kind, Choice):
            if not isinstance(value, str):
                raise TypeError(
                    f"{self.name} must be one of {', '.join(kind.codes)}, got {value!r}"
                )
            if value not in kind.codes:
                raise ValueError(
                    f"unknown {self.name} {value!r} (use {', '.join(kind.codes)})"
                )
            return value
        is_bool = isinstance(value, (bool, np.bool_))
        if kind is bool:
            if is_bool:
                return bool(value)
            if isinstance(value, numbers.Integral) and value in (0, 1):
                return bool(value)
        elif kind is int:
            if isinstance(value, numbers.Integral) and not is_bool:
                return int(value)
        elif kind is float:
            if isinstance(value, numbers.Real) and not is_bool:
                return float(value)
        else:  # a declaration error, not the user's
            raise TypeError(f"option {self.name!r} has an unsupported type {kind!r}")
        article = "an" if self.type_name == "int" else "a"
        raise TypeError(f"{self.name} must be {article} {self.type_name}, got {value!r}")

    def validate(self, value: Any) -> Any:
        """``value`` converted and checked (see :meth:`convert`).

        Raises
        ------
        TypeError, ValueError
            With a message that names the option (not the integrator).
        """
        value = self.convert(value)
        if self.check is not None and not self.check.test(value):
            raise ValueError(f"{self.name} must be {self.check.text}, got {value!r}")
        return value

    def encoded(self, value: Any) -> float:
        """The row entry of a validated ``value``."""
        if self.encode is not None:
            return float(self.encode(value))
        if isinstance(self.type, Choice):
            return float(self.type.codes[value])
        return float(value)

    def describe_default(self) -> str:
        """The default as a user would type it (``true``, ``inf``, ``cosine``)."""
        value = self.default
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, float) and math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return str(value)


#: The viewer's slider of a depth limit: 0 (shown for "no limit") to 32 segments.
DEPTH_PANEL = (0.0, 32.0)


def depth_limit(name: str, help: str) -> Option:
    """An option like ``max_depth``: an int, -1 (the default) for no limit, else >= 1,
    stored with ``NO_LIMIT`` for -1 (``DEPTH_LIMIT``, ``encode_depth_limit``). The
    viewer's slider shows "no limit" as 0 (``DEPTH_PANEL``)."""
    return Option(
        name, int, -1, help, check=DEPTH_LIMIT, encode=encode_depth_limit,
        panel=DEPTH_PANEL,
    )  # fmt: skip


class Options:
    """The options of one integrator, in row order.

    Parameters
    ----------
    *options : Option
        Option ``k`` is stored at offset ``k`` of the row.
    integrator : str
        The integrator's name (its key in ``luxel.integrators.INTEGRATORS``), for
        messages.
    constraints : sequence of Constraint
        Rules between options.
    length : int
        Shortest row (``ROW_LENGTH``); unused entries are 0.
    """

    def __init__(
        self,
        *options: Option,
        integrator: str,
        constraints: Iterable[Constraint] = (),
        length: int = ROW_LENGTH,
    ) -> None:
        self.integrator = integrator
        self._options = {o.name: o for o in options}
        if len(self._options) != len(options):
            raise TypeError(f"integrator {integrator!r} declares an option twice")
        self._offsets = {o.name: k for k, o in enumerate(options)}
        self.constraints = tuple(constraints)
        for c in self.constraints:
            missing = [n for n in c.names if n not in self._options]
            if missing:
                raise TypeError(f"constraint {c.text!r} names unknown options {missing}")
        self.length = max(length, len(options))

    # ---- The collection ----------------------------------------------------------------

    def __iter__(self) -> Iterator[Option]:
        return iter(self._options.values())

    def __len__(self) -> int:
        return len(self._options)

    def __contains__(self, name: object) -> bool:
        return name in self._options

    def __getitem__(self, name: str) -> Option:
        return self._options[name]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._options)

    def offset(self, name: str) -> int:
        """Where option ``name`` sits in the row (for the kernel's ``opts[...]``)."""
        return self._offsets[name]

    def in_panel(self) -> tuple[Option, ...]:
        """The options ``luxel view``'s panel shows, in declaration order."""
        return tuple(o for o in self if o.in_panel)

    def defaults(self) -> dict[str, Any]:
        """Every option's default, by name."""
        return {o.name: o.default for o in self}

    # ---- Validation and the row --------------------------------------------------------

    def _error(self, problem: str) -> LuxelError:
        return LuxelError(f"integrator {self.integrator!r}: {problem}")

    def _unknown(self, key: str) -> LuxelError:
        valid = ", ".join(self._options) or "none"
        return LuxelError(
            f"unknown option {key!r} for integrator {self.integrator!r} (valid: {valid})"
        )

    def resolve(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Every option's value: the defaults with ``overrides``, converted and checked.

        Parameters
        ----------
        overrides : mapping of str to object, optional
            Values that replace the defaults.

        Returns
        -------
        dict of str to object
            Every declared option, in declaration order, as its type (ints given for
            a float option become floats).

        Raises
        ------
        LuxelError
            An unknown option (the valid ones are listed) or an invalid value, on one
            line naming the integrator and the option.
        """
        overrides = overrides or {}
        for key in overrides:
            if key not in self._options:
                raise self._unknown(key)
        values = {}
        for option in self:
            raw = overrides.get(option.name, option.default)
            try:
                values[option.name] = option.validate(raw)
            except (TypeError, ValueError) as err:
                raise self._error(str(err)) from None
        for c in self.constraints:
            args = [values[n] for n in c.names]
            if not c.test(*args):
                got = ", ".join(f"{n}={v!r}" for n, v in zip(c.names, args, strict=True))
                raise self._error(f"need {c.text}, got {got}")
        return values

    def row(self, overrides: Mapping[str, Any] | None = None, /, **kw: Any) -> np.ndarray:
        """The kernel's option row: option ``k``'s encoding at offset ``k``.

        Parameters
        ----------
        overrides : mapping of str to object, optional
            Values that replace the defaults; keyword arguments are added to them
            (``OPTIONS.row(max_depth=3)``).

        Returns
        -------
        (length,) float64 ndarray
            Entries past the last option are 0.

        Raises
        ------
        LuxelError
            As :meth:`resolve`.
        """
        values = self.resolve({**(overrides or {}), **kw})
        row = np.zeros(self.length)
        for option in self:
            row[self._offsets[option.name]] = option.encoded(values[option.name])
        return row

    # ---- Help --------------------------------------------------------------------------

    def help(self, indent: str = "  ") -> str:
        """One line per option, ``name=default  help [type, rule]``, each starting
        with ``indent``; ``(no options)`` for an integrator without any."""
        if not self._options:
            return f"{indent}(no options)"
        left = [f"{o.name}={o.describe_default()}" for o in self]
        width = max(map(len, left))
        lines = []
        for head, o in zip(left, self, strict=True):
            kind = o.type_name + (f", {o.check.text}" if o.check is not None else "")
            lines.append(f"{indent}{head:<{width}}  {o.help} [{kind}]")
        return "\n".join(lines)
