"""The book's chapters show and explain: no function definitions and no asserts in their code.

The analysis lives in the package (``replication.tables`` and the modules of the sections),
the formatting in ``book/booktools.py``, the checks in the tests.
"""

import ast
import re
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parent.parent / "book"

FORBIDDEN = {
    ast.FunctionDef: "a function definition",
    ast.AsyncFunctionDef: "a function definition",
    ast.Lambda: "a lambda",
    ast.ClassDef: "a class definition",
    ast.Assert: "an assert",
}


def code_cells(text: str) -> list[tuple[int, str]]:
    """``(line, code)`` of every ``{code-cell}`` of a MyST notebook, its option lines left out."""
    cells = []
    for m in re.finditer(r"^```\{code-cell\}[^\n]*\n(.*?)^```", text, flags=re.S | re.M):
        lines = m.group(1).splitlines()
        while lines and lines[0].startswith(":"):
            lines = lines[1:]
        cells.append((text[: m.start()].count("\n") + 1, "\n".join(lines)))
    return cells


def test_code_cells_are_found():
    text = "x\n```{code-cell} ipython3\n:tags: [remove-cell]\n\ndef f():\n    pass\n```\n"
    (line, code), *rest = code_cells(text)
    assert not rest and line == 2 and code.strip().startswith("def f")


@pytest.mark.parametrize("chapter", sorted(p.name for p in BOOK.glob("*.md")))
def test_a_chapter_defines_nothing_and_asserts_nothing(chapter):
    found = []
    for line, code in code_cells((BOOK / chapter).read_text()):
        for node in ast.walk(ast.parse(code)):
            if type(node) in FORBIDDEN:
                found.append(f"{chapter}, cell at line {line} (+{node.lineno - 1}): {FORBIDDEN[type(node)]}")
    assert not found, "\n".join(found)
