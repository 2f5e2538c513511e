# ruff: noqa
"""Constructs whose canonical text must be the same under every supported Python.

Never imported or run: tests/engine/test_identity.py reads it as text and compares its digest
between interpreters. It must parse under the oldest supported Python (3.11), so no 3.12 syntax
(``type`` statements, ``class C[T]``, quotes reused inside an f-string).
"""

from __future__ import annotations

import dataclasses
import functools as ft
from . import sibling
from .. import parent as p
from typing import TYPE_CHECKING, Generic, TypeVar

if TYPE_CHECKING:
    from collections.abc import Iterator
else:
    Iterator = None

T = TypeVar("T")
GLOBAL = 0


# functions: defaults, annotations, positional-only, *args, keyword-only, **kw, decorators
@ft.lru_cache(maxsize=None)
@staticmethod
def function(a: int, b: float = 1.5, /, c: str = "c", *args: int, d, e: bytes = b"e",
             **kw: object) -> tuple[int, ...]:
    """A function's docstring."""
    global GLOBAL
    GLOBAL += 1
    return a, b, c, args, d, e, kw


def no_arguments():
    pass


def only_keywords(*, a=None, b=...):
    return a


def defaults_of_every_kind(a=-1, b=+2.5, c=3j, d=1e-7, e=0x1F, f=0o17, g=0b101, h=1_000_000,
                           i=True, j=None, k=(), l=[], m={}, n=set(), o=frozenset({1})):
    return locals()


# classes: bases, keywords, decorators, a dataclass with attribute docstrings
class Base:
    pass


class Meta(type):
    def __new__(mcs, name, bases, namespace, **kw):
        return super().__new__(mcs, name, bases, namespace)


class Derived(Base, Generic[T], metaclass=Meta, flag=True):
    """A class's docstring."""

    attribute: int = 0
    """An attribute's docstring."""

    def method(self) -> Derived:
        return self

    @property
    def value(self):
        return self.attribute

    @value.setter
    def value(self, new):
        self.attribute = new


@dataclasses.dataclass(frozen=True)
class Config:
    """A dataclass."""

    name: str
    """Its name."""
    steps: int = 10
    """How many steps."""
    rates: tuple[float, ...] = (0.1, 0.2)
    extra: dict[str, int] = dataclasses.field(default_factory=dict)
    """Extra settings."""


# expressions
def expressions(xs, ys, n, obj):
    square = lambda x, *, k=2: x ** k
    no_args = lambda: None
    as_list = [x * 2 for x in xs if x if not x % 3]
    as_set = {x for x in xs}
    as_dict = {x: y for x, y in zip(xs, ys) if x != y}
    nested = [(x, y) for x in xs for y in ys if x < y]
    generator = sum(x for x in xs)
    generator2 = (x for x in xs for _ in range(2))
    if (count := len(xs)) > 10:
        pass
    walrus_in_comprehension = [y for x in xs if (y := x + 1)]
    chained = 0 < n <= 10 != 11 is not None
    membership = n in xs and n not in ys or not n
    conditional = "big" if n > 10 else "small" if n > 5 else "tiny"
    arithmetic = (n + 1 - 2 * 3 / 4 // 5 % 6 @ obj) ** -n
    bits = ~n & 0xFF | n ^ 1 << 2 >> 1
    slices = xs[1:], xs[:-1], xs[::2], xs[1:2:3], xs[:, 0], xs[..., None], xs[::]
    starred = [*xs, *ys], {**obj, "k": 1}, (*xs,), print(*xs, **obj)
    first, *rest = xs
    (a, b), c = (1, 2), 3
    a = b = c = 0
    a += 1; b -= 1; c *= 2; a /= 2; a //= 2; a %= 2; a **= 2; a @= obj
    a &= 1; a |= 1; a ^= 1; a <<= 1; a >>= 1
    annotated: int = 0
    only_annotated: list[int]
    obj.attr.sub = obj[0][1]
    call = obj.method(1, *xs, key=2, **obj)
    subscripted = obj[n](n)[0].x
    is_none = obj is None or obj is not Ellipsis
    return locals()


# strings: concatenation, prefixes, bytes, f-strings
def strings(x, y, width, precision, items):
    plain = "double" 'single' """triple""" '''triple single'''
    concatenated = ("first "
                    "second "
                    'third')
    raw = r"\d+\s*" R'\n'
    unicode_prefix = u"unicode" "after"
    plain_then_unicode = "plain" u"unicode"
    escaped = "tab\there\nnew line \\ backslash \x41 \u00e9 \U0001F600 \N{BULLET} \0"
    non_ascii = "é ü 漢字 😀 ‰"
    new_in_unicode_15 = "🛜"  # printable to repr() from 3.12 only
    data = b"bytes" b'\x00\xff' rb"\raw" Rb'\B' bR"\c"
    empty = "", b"", f"", "" f"", f"" ""
    simple = f"{x}"
    literal_only = f"no fields"
    around = f"before {x} after"
    conversions = f"{x!r} {x!s} {x!a}"
    format_spec = f"{x:>10} {x:.3f} {x:,} {x:%Y-%m-%d} {x:=10}"
    nested_spec = f"{x:{width}} {x:{width}.{precision}} {x:>{width}} {x:{width}>}"
    nested_spec_text = f"{x:a{width}b} {x:{width}{precision}} {x:\t{width}}"
    empty_spec = f"{x:} {x!r:}"
    debug = f"{x=} {x = } {x=!s} {x=:>10} {x=!r:^{width}} {x.y=}"
    nested = f"outer {f'inner {x}'} {f'{y!r:>{width}}'}"
    braces = f"{{literal}} {{{x}}} {x:{{}}>10}"
    mixed = "plain " f"{x} " "more " f"{y!r:{width}}" " end"
    unicode_and_f = u"u" f"{x}"
    raw_f = rf"\d{x}\n" fr'{y}\s' Rf"{x}" fR'{y}'
    multi_line = f"""first {x}
second {y:>{width}}
"""
    continued = f"a\
b{x}"
    expression_inside = f"{x + 1} {items[0]} {items['key']} {(lambda: 1)()} {x if x else y}"
    walrus_inside = f"{(n := 10)} {n}"
    dict_inside = f"{ {'a': 1}['a'] }"
    percent = "%s %d" % (x, 1)
    return locals()


# statements
def statements(path, items):
    try:
        value = int(path)
    except ValueError as error:
        raise RuntimeError("wrapped") from error
    except (TypeError, KeyError):
        raise
    except Exception:
        value = None
    else:
        value += 1
    finally:
        del items[0]
    try:
        pass
    finally:
        pass
    try:
        raise ExceptionGroup("group", [ValueError(1)])
    except* ValueError as group:
        pass
    except* (TypeError, KeyError):
        pass
    with open(path) as first, open(path) as second, open(path):
        pass
    with (open(path) as first,
          open(path) as second):
        pass
    for i, item in enumerate(items):
        if i == 0:
            continue
        elif i > 10:
            break
        else:
            pass
    else:
        pass
    while items:
        items.pop()
        if not items:
            break
    else:
        pass
    assert items == [], "not empty"
    assert items is not None
    del items[:], path
    x = y = 0

    def counter():
        nonlocal x
        x += 1
        return x

    import os, os.path as osp
    from os import path as p, sep
    return counter


def generators(xs):
    yield
    yield 1
    received = yield 2
    yield from xs
    return received


async def asynchronous(source, lock, xs):
    await source.start()
    async for item in source:
        await item
    else:
        pass
    async with lock as held, lock:
        pass
    results = [x async for x in source if await x]
    awaited = [await x for x in xs]
    async_gen = (x async for x in source)
    return results


async def async_generator():
    yield 1


# match statements: every pattern kind
def matching(command):
    match command:
        case 0 | 1 | -1 | 1.5 | 2j | -1 + 2j | "text" | b"bytes":
            return "literal or"
        case None:
            return "None"
        case True:
            return "True"
        case False:
            return "False"
        case [first, *rest]:
            return "sequence and star"
        case (a, b, *_):
            return "tuple and wildcard star"
        case []:
            return "empty sequence"
        case {"key": value, **others}:
            return "mapping and rest"
        case {}:
            return "empty mapping"
        case Derived(attribute=0, value=v):
            return "class with keywords"
        case Config("name", 10) if command.steps > 0:
            return "class positional with guard"
        case Base():
            return "class empty"
        case str() as text:
            return "as"
        case Config.name | ft.partial:
            return "value"
        case [Config(name=("a" | "b") as name), {"k": [1, 2, *_]}]:
            return "nested"
        case x if x:
            return "capture with guard"
        case _:
            return "wildcard"


if __name__ == "__main__":
    print(function, "main")
