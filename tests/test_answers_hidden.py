"""No exercise's answer is shown before the exercise: students predict or derive it, they do not look it up.

For every registered numeric exercise (``twolink.exercises._REGISTRY``, not the code ones or the specifications), its
reference value is written the ways a page prints numbers (2, 3 and 4 significant digits; 1 to 3
decimals; the rounded integer) and searched for in the chapter's built page (``_build/html``, which
``make test`` builds: the prose, the equations' TeX and every executed output, not the code cells' source,
whose plotting arguments are full of incidental numbers) *before* the
code cell that calls ``check("<id>", ...)``. Solution dropdowns (of earlier exercises) are not searched:
the reader opens them on purpose, and the student edition drops them.

Trivial forms are skipped because they stand everywhere for other reasons: forms with fewer than
two significant digits (``0``, ``1``, ``2``, ``0.5``, ``0.05``, ``0.20``), two-digit forms between 1 and 10
(``1.3``, ``2.5``: coordinates, gains and times are full of them), and two-digit multiples of 5
(``10``, ``45``, ``90``: periods, angles, limits); a two-digit rounded integer is searched only when the
value is within 1 % of it (``46`` for 46.03, not ``22`` for 21.6). Booleans and words are not searched.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from tests.browser.conftest import IN_CI
from twolink import RobotParams
from twolink.exercises._base import _REGISTRY

ROOT = Path(__file__).resolve().parents[1]
HTML = ROOT / "_build" / "html"


def significant_digits(form: str) -> int:
    """Significant digits of a printed number; trailing zeros after the point do not count ("0.20": 1)."""
    f = form.lstrip("-")
    if "." in f:
        f = f.rstrip("0").rstrip(".")
    return len(f.replace(".", "").lstrip("0").rstrip("0" if "." not in form else "")) or 0


def is_trivial(form: str) -> bool:
    """Too common to mean anything (see the module docstring).

    Examples
    --------
    >>> [is_trivial(f) for f in ("0", "2", "0.5", "0.05", "0.20", "1.3", "45", "46", "0.049", "1.0", "1.35")]
    [True, True, True, True, True, True, True, False, False, True, False]
    """
    digits = significant_digits(form)
    v = abs(float(form))
    if digits < 2 or v == 0:
        return True
    if digits == 2 and 1 <= v < 10:
        return True  # "1.3", "2.5": coordinates, gains, times everywhere
    if re.fullmatch(r"-?\d+(\.0*)?", form) and v.is_integer():
        return v < 10 or (v < 100 and v % 5 == 0)
    return False


def printed_forms(value: float) -> set[str]:
    """The ways a page would print ``value`` (without sign), trivial ones removed.

    Examples
    --------
    >>> sorted(printed_forms(0.049051))
    ['0.049', '0.04905', '0.0491']
    >>> sorted(printed_forms(46.03))
    ['46', '46.0', '46.03', '46.030']
    >>> sorted(printed_forms(21.6))
    ['21.6', '21.60', '21.600']
    """
    v = abs(float(value))
    if not np.isfinite(v):
        return set()
    forms = {f"{v:.{n}g}" for n in (2, 3, 4)} | {f"{v:.{d}f}" for d in (1, 2, 3)}
    forms |= {f"{v:.{n}g}".rstrip("0").rstrip(".") for n in (2, 3, 4)}
    if v >= 100 or (v >= 10 and abs(v - round(v)) <= 0.01 * v):  # "46" for 46.03, not "22" for 21.6
        forms.add(str(round(v)))
    forms = {f for f in forms if f and "e" not in f and not (re.fullmatch(r"\d{2}", f) and abs(v - round(v)) > 0.01 * v)}
    sig4 = float(f"{v:.4g}")
    forms = {f for f in forms if abs(float(f) - v) <= 0.051 * max(abs(v), 1e-300) and significant_digits(f) <= 5}
    return {f for f in forms if not is_trivial(f) and (float(f) != 0 or sig4 == 0)}


def numeric_exercises() -> list[str]:
    out = []
    for ex_id, ex in sorted(_REGISTRY.items()):
        if ex.is_code or ex.judge is not None:
            continue
        out.append(ex_id)
    return out


@cache
def page_text_before_checks(page: Path) -> dict[str, str]:
    """For each exercise id checked on the page: the page's text before the cell with its check call."""
    from bs4 import BeautifulSoup

    soup = BeautifulSoup(page.read_text(), "html.parser")
    article = soup.select_one("article") or soup.body
    for junk in article.select("script, style, details.sd-dropdown, div.sd-dropdown"):
        junk.decompose()
    parts, seen, out = [], set(), {}
    for node in article.descendants:
        if getattr(node, "name", None) == "div" and "cell" in (node.get("class") or []):
            text = node.get_text()
            for ex_id in re.findall(r"""\bcheck\(\s*["']([\d.]+)["']""", text):
                if ex_id not in seen:
                    seen.add(ex_id)
                    out[ex_id] = "".join(parts)
        elif isinstance(node, str) and node.find_parent("div", class_="cell_input") is None:
            parts.append(str(node))
    return out


def chapter_page(ex_id: str) -> Path | None:
    chapter = int(ex_id.split(".")[0])
    pages = sorted((HTML / "notebooks").glob(f"{chapter:02d}_*.html"))
    return pages[0] if pages else None


@pytest.fixture(scope="module")
def built():
    if not (HTML / "index.html").exists():
        msg = "the book is not built (_build/html): run `make book` first"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    return HTML


@pytest.mark.parametrize("ex_id", numeric_exercises())
def test_answer_is_not_shown_before_its_exercise(built, ex_id):
    ex = _REGISTRY[ex_id]
    page = chapter_page(ex_id)
    assert page is not None, f"no chapter page for exercise {ex_id}"
    before = page_text_before_checks(page)
    assert ex_id in before, f"{page.name} never calls check({ex_id!r}, ...)"
    value = ex.expected(RobotParams())
    if isinstance(value, (bool, np.bool_, str)):
        return  # a yes/no or one-word answer cannot be searched for; the page must still ask it (above)
    text = before[ex_id]
    found = []
    for v in np.ravel(np.asarray(value, dtype=float))[:12]:
        for form in sorted(printed_forms(v)):
            for m in re.finditer(rf"(?<![\w.])(?<!e-)(?<!e\+){re.escape(form)}(?![\d])", text):
                if text[m.end() : m.end() + 1] == "." and text[m.end() + 1 : m.end() + 2].isdigit():
                    continue  # a longer number that starts with the form
                found.append(f"{form!r} in ...{' '.join(text[max(0, m.start() - 80) : m.end() + 40].split())}...")
                break
    assert not found, f"exercise {ex_id} ({ex.title}): its answer is shown before the exercise:\n" + "\n".join(found[:5])
