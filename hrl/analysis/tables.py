"""How the book prints numbers and tables: as the thesis prints them, for reading.

Every chapter formats its tables through these functions, so that a number looks the same on
every page: three significant figures (97.3, 4160, 8.91·10⁶, 2.26·10⁻²), p-values as the thesis
gives them (0.82, 6.5·10⁻⁶), and tables as Markdown with no index column and no ``NaN``.
"""

from __future__ import annotations

import math
import re

import pandas as pd

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")

#: What a table shows where a value does not exist; the caption says why.
MISSING = "–"


#: What a code name looks like where the reader reads prose, a caption or an axis: a dotted name
#: of the library or of numpy or scipy, an experiment's identifier, a path of the repository's
#: code or caches, or a configuration assignment. The book says them in words.
CODE_NAME = re.compile(
    r"\b(?:hrl|numpy|scipy)\.\w"          # hrl.analysis.stats.welch, numpy.linalg.lstsq
    r"|\b[23]d-[a-z]|\bfield3d-"          # 2d-flat-wa, 3d-discovery-pose, field3d-videos
    r"|(?<![\w.-])(?:data|tests|hrl|benchmarks)/"  # data/2d-flat-wa, tests/analysis/...
    r"|\w+=\"")                           # lwr_fit="minnorm"


def missing(x) -> bool:
    """Whether ``x`` is None or not a number: it prints as ``MISSING``."""
    return x is None or (isinstance(x, float) and math.isnan(x))


def sig(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures, as the thesis prints it.

    Plain notation from 0.1 up to 10⁴ (97.3, 4160, 0.275), otherwise a mantissa and a power of
    ten with a middle dot (8.91·10⁶, 2.26·10⁻²). Not-a-number and None print as ``MISSING``.
    """
    if missing(x):
        return MISSING
    x = float(x)
    if digits < 1:
        raise ValueError(f"digits must be at least 1, got {digits}")
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    if 0.1 <= abs(x) < 1e4:
        places = digits - 1 - int(math.floor(math.log10(abs(x))))
        rounded = round(x, places)
        # rounding can carry into a new digit (99.96 -> 100.0): recount the places
        magnitude = int(math.floor(math.log10(abs(x))))
        if rounded != 0 and int(math.floor(math.log10(abs(rounded)))) != magnitude:
            places -= 1
            rounded = round(x, places)
        return f"{rounded:.{max(places, 0)}f}".replace("-", "−")
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa.replace('-', '−')}·10{str(int(exponent)).translate(_SUPERSCRIPT)}"


def whole(x: float) -> str:
    """A count or a mean of counts as a whole number (Table 2.3a prints 4160)."""
    if missing(x):
        return MISSING
    return f"{float(x):.0f}"


def plain(x) -> str:
    """A parameter as it is written, with no digits added (0.2, 0.99, 5, 30, 1000)."""
    if missing(x):
        return MISSING
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"plain() prints numbers, got {x!r}")
    return f"{x:g}".replace("-", "−") if abs(x) < 1e6 else sig(x)


def p_value(p: float) -> str:
    """A p-value to two significant figures, as §2.5 and §3.5 print them (0.82, 6.5·10⁻⁶)."""
    if missing(p):
        return MISSING
    if p >= 0.001:
        return f"{float(p):.2g}"
    return sig(p, 2)


def fixed(x: float, places: int) -> str:
    """``x`` with ``places`` decimals and a true minus sign (−0.25)."""
    if missing(x):
        return MISSING
    return f"{x:.{places}f}".replace("-", "−")


def setting(x: float) -> str:
    """A setting as printed: 2.5, 10, 1.3, 36 (no trailing zeros), a true minus sign."""
    return f"{float(x):g}".replace("-", "−")


def pm(mean: float, sd: float, places: int = 3) -> str:
    """``mean ± sd`` with ``places`` decimals."""
    if missing(mean):
        return MISSING
    return f"{fixed(mean, places)} ± {fixed(sd, places)}"


def percent(x: float, places: int = 1) -> str:
    """A share as a percentage with ``places`` decimals (0.125: 12.5%)."""
    if missing(x):
        return MISSING
    return f"{100 * x:.{places}f}%"


def phase(phi: float) -> str:
    """A phase in rad as the thesis prints it: 0, π/2, π, −π/2; otherwise three decimals."""
    for value, text in ((0.0, "0"), (math.pi / 2, "π/2"), (math.pi, "π"), (-math.pi / 2, "−π/2")):
        if abs(phi - value) < 1e-9:
            return text
    return fixed(phi, 3)


def markdown(frame: pd.DataFrame) -> str:
    """A table for reading: Markdown, no index column, every cell as already formatted text.

    Cells that are not strings are refused, so that no raw float (``1.000000``, ``NaN``) reaches
    a page: format them with ``sig``, ``whole`` or ``p_value`` first. A ``|`` in a cell or a
    header (``P(T | I)``) is escaped, so that it does not split the cell.
    """
    for column in frame.columns:
        for value in frame[column]:
            if not isinstance(value, str):
                raise TypeError(f"column {column!r} holds {value!r} ({type(value).__name__}); "
                                "format every cell as text (sig, whole, p_value, ...)")
    frame = frame.apply(lambda column: column.str.replace("|", r"\|", regex=False))
    frame.columns = [str(c).replace("|", r"\|") for c in frame.columns]
    return frame.to_markdown(index=False, disable_numparse=True)
