import pandas as pd
import pytest

from hrl.analysis.tables import MISSING, markdown, p_value, plain, sig, whole


@pytest.mark.parametrize("x, text", [
    (4160.0, "4160"), (97.3, "97.3"), (116.0, "116"), (8.91e6, "8.91·10⁶"), (2.26e-2, "2.26·10⁻²"),
    (3.05e-4, "3.05·10⁻⁴"), (0.275, "0.275"), (99.96, "100"), (0.0, "0"), (-12.34, "−12.3"),
    (12345.0, "1.23·10⁴"), (float("nan"), MISSING), (None, MISSING),
])
def test_sig_prints_as_the_thesis(x, text):
    assert sig(x) == text


def test_whole_and_p_value():
    assert whole(4160.4) == "4160" and whole(float("nan")) == MISSING
    assert p_value(0.82) == "0.82" and p_value(0.0204) == "0.02" and p_value(6.5e-6) == "6.5·10⁻⁶"
    assert p_value(2.2e-11) == "2.2·10⁻¹¹"


def test_markdown_refuses_unformatted_cells():
    good = pd.DataFrame({"measure": ["steps"], "ours": [sig(4160.0)]})
    text = markdown(good)
    assert "4160" in text and "|   0 |" not in text and text.splitlines()[0].startswith("| measure")
    with pytest.raises(TypeError, match="column 'ours' holds 4160.0"):
        markdown(pd.DataFrame({"ours": [4160.0]}))


@pytest.mark.parametrize("x, text", [
    (0.2, "0.2"), (0.99, "0.99"), (5, "5"), (30.0, "30"), (1000.0, "1000"), (2.5, "2.5"),
    (0.0, "0"), (-1.5, "−1.5"), (float("nan"), MISSING),
])
def test_plain_prints_parameters_as_written(x, text):
    assert plain(x) == text


def test_plain_refuses_what_is_not_a_number():
    with pytest.raises(TypeError):
        plain("0.2")


def test_markdown_escapes_pipes_in_cells_and_headers():
    text = markdown(pd.DataFrame({"P(n | I)": ["P(T | I)", "0.99"]}))
    lines = text.splitlines()
    assert r"P(n \| I)" in lines[0] and r"P(T \| I)" in lines[2]
    # every row still has exactly one cell: two unescaped pipes round it
    for line in lines:
        assert line.replace(r"\|", "").count("|") == 2
