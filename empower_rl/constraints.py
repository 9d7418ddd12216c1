"""What a setting accepts, declared once: on the parameter that takes it.

A constructor that a config's ``_target_`` names writes its constraints in its hints:
``lr: Positive``, ``members: Annotated[int, AtLeast(2, "members")]``,
``scale: Literal["state", "param"]``; a plain ``bool`` hint accepts true or false. The
preflight (:func:`empower_rl.validation.check_settings`) reads them off the signature
(:func:`parameter_rules`) and refuses a bad value in one line before a run directory is
written; :func:`check_arguments` applies the same rules where code calls the constructor.
"""

from __future__ import annotations

import fnmatch
import functools
import inspect
import math
import types
import typing
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Annotated, Any


def show(value: Any) -> str:
    """A value as the command line spells it (``null``, ``true``)."""
    return "null" if value is None else str(value).lower() if isinstance(value, bool) else str(value)


class Rule:
    """What a setting accepts: ``accepts(value)``, and the words an error uses for it."""

    def __init__(self, says: str, accepts: Callable[[Any], bool]) -> None:
        self.says, self.accepts = says, accepts

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.says!r})"

    def or_null(self) -> Rule:
        return Rule(f"{self.says} or null", lambda v: v is None or self.accepts(v))

    def refusal(self, key: str, value: Any) -> str:
        """The one line refusing ``key=value``."""
        return f"{key}={show(value)}: must be {self.says}"


class Choice(Rule):
    """One of a ``Literal``'s values (``None`` among them for ``Literal[...] | None``)."""

    def __init__(self, choices: Sequence[Any]) -> None:
        self.choices = tuple(choices)
        super().__init__("one of " + ", ".join(map(show, self.choices)), lambda v: v in self.choices)

    def or_null(self) -> Rule:
        return self if None in self.choices else Choice((*self.choices, None))

    def refusal(self, key: str, value: Any) -> str:
        return f"{key}={show(value)}: choose one of " + ", ".join(map(show, self.choices))


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:  # finite: an inf or nan setting is never meant
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class AtLeast(Rule):
    """An integer >= ``minimum``, "a number of <what> >= ..." in errors when ``what`` is given:
    ``members: Annotated[int, AtLeast(2, "members")]``."""

    def __init__(self, minimum: int, what: str = "") -> None:
        says = f"a number of {what} >= {minimum}" if what else f"an integer >= {minimum}"
        super().__init__(says, lambda v: _is_int(v) and v >= minimum)


POSITIVE_INT = Rule("a positive integer", lambda v: _is_int(v) and v > 0)
NON_NEGATIVE_INT = Rule("an integer >= 0", lambda v: _is_int(v) and v >= 0)
POSITIVE = Rule("a number > 0", lambda v: _is_number(v) and v > 0)
NON_NEGATIVE = Rule("a number >= 0", lambda v: _is_number(v) and v >= 0)
NUMBER = Rule("a finite number", _is_number)
BOOL = Rule("true or false", lambda v: isinstance(v, bool))
DISCOUNT = Rule("a number in (0, 1]", lambda v: _is_number(v) and 0 < v <= 1)
FRACTION = Rule("a number in [0, 1]", lambda v: _is_number(v) and 0 <= v <= 1)
OPEN_FRACTION = Rule("a number in (0, 1)", lambda v: _is_number(v) and 0 < v < 1)
LAYERS = Rule("a list of positive integers (hidden units per layer)",
              lambda v: isinstance(v, (list, tuple)) and all(_is_int(x) and x > 0 for x in v))
INTERVAL = Rule("a pair [low, high] with low < high",
                lambda v: isinstance(v, (list, tuple)) and len(v) == 2 and all(map(_is_number, v)) and v[0] < v[1])

# the hints the constructors write (``X | None`` accepts null too)
PositiveInt = Annotated[int, POSITIVE_INT]
NonNegativeInt = Annotated[int, NON_NEGATIVE_INT]
Positive = Annotated[float, POSITIVE]
NonNegative = Annotated[float, NON_NEGATIVE]
Finite = Annotated[float, NUMBER]
Discount = Annotated[float, DISCOUNT]  # (0, 1]: gamma, tau
Fraction = Annotated[float, FRACTION]  # [0, 1]
OpenFraction = Annotated[float, OPEN_FRACTION]  # (0, 1)
Layers = Annotated[Sequence[int], LAYERS]
Interval = Annotated[tuple[float, float], INTERVAL]


def _without_none(hint: Any) -> tuple[Any, bool]:
    """``(hint less None, whether it allowed None)`` for ``X | None``; a wider union as it is."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        members = [m for m in typing.get_args(hint) if m is not type(None)]
        nullable = len(members) < len(typing.get_args(hint))
        if len(members) == 1:
            return members[0], nullable
        if nullable:
            return typing.Union[tuple(members)], True
    return hint, False


def rule_of(hint: Any) -> Rule | None:
    """The rule a hint declares: an ``Annotated`` :class:`Rule`, a ``Literal``'s choices,
    ``bool``; with ``| None``, null as well. None for a hint that declares none."""
    inner, nullable = _without_none(hint)
    rule = None
    if typing.get_origin(inner) is Annotated:
        rule = next((m for m in inner.__metadata__ if isinstance(m, Rule)), None) or rule_of(typing.get_args(inner)[0])
    elif typing.get_origin(inner) is typing.Literal:
        rule = Choice(typing.get_args(inner))
    elif typing.get_origin(inner) in (typing.Union, types.UnionType) and all(
            typing.get_origin(m) is typing.Literal for m in typing.get_args(inner)):
        rule = Choice([c for m in typing.get_args(inner) for c in typing.get_args(m)])
    elif inner is bool:
        rule = BOOL
    return rule.or_null() if rule is not None and nullable else rule


def _rules(key: str, hint: Any) -> dict[str, Rule]:
    """The rules of parameter ``key`` by dotted pattern: its own, or its entries' for a
    ``TypedDict`` (``adaptive.average``) or a ``Mapping[str, X]`` (``weights.*``)."""
    rule = rule_of(hint)
    if rule is not None:
        return {key: rule}
    inner, _ = _without_none(hint)
    if typing.is_typeddict(inner):
        fields = typing.get_type_hints(inner, include_extras=True)
        return {k: r for name, h in fields.items() for k, r in _rules(f"{key}.{name}", h).items()}
    if typing.get_origin(inner) in (Mapping, dict) and len(typing.get_args(inner)) == 2:
        return _rules(f"{key}.*", typing.get_args(inner)[1])
    return {}


@functools.lru_cache(maxsize=None)
def parameter_rules(target: Callable) -> dict[str, Rule]:
    """The rules that ``target``'s (a class's ``__init__``, or a function's) hints declare, by
    dotted key pattern (fnmatch, ``*`` spans dots); {} where the hints do not resolve."""
    try:
        hints = typing.get_type_hints(target.__init__ if inspect.isclass(target) else target, include_extras=True)
    except Exception:  # a hint naming a TYPE_CHECKING-only import: nothing to read
        return {}
    return {k: r for name, hint in hints.items() if name != "return" for k, r in _rules(name, hint).items()}


def rule_in(rules: Mapping[str, Rule], key: str) -> Rule | None:
    """The rule of the dotted ``key``: the first pattern of ``rules`` it matches."""
    return next((rule for pattern, rule in rules.items() if fnmatch.fnmatchcase(key, pattern)), None)


def _entries(values: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for key, value in values.items():
        if isinstance(value, Mapping):
            yield from _entries(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def check_arguments(target: Callable, **values: Any) -> None:
    """A ``ValueError`` naming the first of ``values`` that the rule of its parameter of
    ``target`` refuses (nested mappings by their dotted keys): the same rule the preflight
    applies to the config, for code that builds ``target`` itself."""
    rules = parameter_rules(target)
    for key, value in _entries(values):
        rule = rule_in(rules, key)
        if rule is not None and not rule.accepts(value):
            raise ValueError(rule.refusal(key, value))
