"""Every chapter of the book executes on its own, as the README's "Rerunning one chapter" does.

Each text notebook under book/ that holds code is converted to a notebook in a temporary folder
and executed with its working directory in book/, where the book's build runs it. A cell that
raises fails the test. The book's build executes them all as well, so the default test run leaves
them out: ``pytest -m chapters`` runs them.
"""

from pathlib import Path

import jupytext
import pytest
from nbclient import NotebookClient

BOOK = Path(__file__).resolve().parents[1] / "book"
#: Every page with code cells: the chapters, their sections, the appendices and the pages
#: around them (the scorecard, the sensitivity page, the reproduction index).
CHAPTERS = sorted(p for p in BOOK.glob("*.md") if "```{code-cell}" in p.read_text(encoding="utf-8"))
#: The build's limit per cell (_config.yml, execute.timeout).
TIMEOUT = 600


def test_chapters_found():
    assert [p.name for p in CHAPTERS if p.name.startswith("ch")], "no chapter with code found"
    assert {"scorecard.md", "sensitivity.md", "baseline.md"} <= {p.name for p in CHAPTERS}


@pytest.mark.chapters
@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_executes(chapter, tmp_path):
    source = tmp_path / f"{chapter.stem}.ipynb"
    jupytext.write(jupytext.read(chapter), source)
    notebook = jupytext.read(source)
    client = NotebookClient(notebook, timeout=TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(BOOK)}})
    client.execute()
    assert any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code")
