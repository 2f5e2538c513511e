"""How the book prints numbers and tables: as the thesis prints them, for reading.

Every chapter formats its tables through these functions, so that a number looks the same on
every page: three significant figures (97.3, 4160, 8.91·10⁶, 2.26·10⁻²), p-values as the thesis
gives them (0.82, 6.5·10⁻⁶), and tables as Markdown with no index column and no ``NaN``.
"""

from __future__ import annotations

import math

import pandas as pd

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")

#: What a table shows where a value does not exist; the caption says why.
MISSING = "–"


def sig(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures, as the thesis prints it.

    Plain notation from 0.1 up to 10⁴ (97.3, 4160, 0.275), otherwise a mantissa and a power of
    ten with a middle dot (8.91·10⁶, 2.26·10⁻²). Not-a-number and None print as ``MISSING``.
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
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
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return MISSING
    return f"{float(x):.0f}"


def plain(x) -> str:
    """A parameter as it is written, with no digits added (0.2, 0.99, 5, 30, 1000)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return MISSING
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"plain() prints numbers, got {x!r}")
    return f"{x:g}".replace("-", "−") if abs(x) < 1e6 else sig(x)


def p_value(p: float) -> str:
    """A p-value to two significant figures, as §2.5 and §3.5 print them (0.82, 6.5·10⁻⁶)."""
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return MISSING
    if p >= 0.001:
        return f"{float(p):.2g}"
    return sig(p, 2)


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
                                "format every cell as text (hrl.analysis.tables.sig, whole, p_value)")
    frame = frame.apply(lambda column: column.str.replace("|", r"\|", regex=False))
    frame.columns = [str(c).replace("|", r"\|") for c in frame.columns]
    return frame.to_markdown(index=False, disable_numparse=True)
