"""What the grader writes: ``grades.csv`` and one self-contained feedback page per student.

Both are written by :func:`write` from the grader's own memory after every submission has finished,
into a fresh folder that then replaces the output folder as a whole: nothing a submission might have
put there survives, and a run that fails half-way leaves the previous sheet as it was.
"""

from __future__ import annotations

import csv
import html
import shutil
from collections import defaultdict
from pathlib import Path

COLUMNS = ["student", "notebook", "item", "points", "max_points"]
STYLE = (
    "body{font-family:system-ui,sans-serif;max-width:60rem;margin:2rem auto;padding:0 1rem;color:#111}"
    "table{border-collapse:collapse;width:100%}th,td{border:1px solid #999;padding:.4rem;vertical-align:top;text-align:left}"
    "th{background:#eee}pre{white-space:pre-wrap;margin:0;font-size:.9em}.ok{color:#064}.no{color:#900}"
)


def _points(value: float | None) -> str:
    return "" if value is None else f"{value:g}"


def write_csv(results: list, path: Path) -> None:
    """One row per (student, notebook, item); a manual item's points cell is empty."""
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in results:
            w.writerow([r.student, r.notebook, r.item.id, _points(r.points), f"{float(r.item.points):g}"])


def _row(r) -> str:
    e = html.escape
    if r.points is None:
        verdict = '<span class="no">marked by the instructor</span>' if r.answer is not None else "no answer"
    else:
        cls = "ok" if r.points == r.item.points else "no"
        verdict = f'<span class="{cls}">{_points(r.points)} / {float(r.item.points):g}</span>'
    details = [f"<pre>{e(r.failing)}</pre>"] if r.failing else []
    details += [f"<p>{e(n)}</p>" for n in r.notes]
    if r.answer is not None:
        details.append(f"<p>Your answer:</p><pre>{e(r.answer)}</pre>")
    return (
        f"<tr><td>{e(r.item.id)}</td><td>{verdict}</td><td>{e(r.item.describe)}</td><td>{''.join(details) or 'passed'}</td></tr>"
    )


def feedback_page(student: str, results: list, sandbox: list[str]) -> str:
    """The HTML of one student's page: per notebook, per item: points, what was tested, what went wrong."""
    e = html.escape
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Feedback: {e(student)}</title>"]
    parts.append(f"<style>{STYLE}</style></head><body><h1>Feedback for {e(student)}</h1>")
    by_notebook = defaultdict(list)
    for r in results:
        by_notebook[r.notebook].append(r)
    for notebook, rows in by_notebook.items():
        got = sum(r.points or 0.0 for r in rows if r.points is not None)
        auto = sum(float(r.item.points) for r in rows if r.item.kind != "manual")
        parts.append(f"<h2>{e(notebook)}: {got:g} of {auto:g} automatic points</h2>")
        parts += [f"<p>{e(note)}</p>" for note in rows[0].context]
        parts.append("<table><tr><th scope='col'>item</th><th scope='col'>points</th><th scope='col'>what was tested</th>")
        parts.append("<th scope='col'>result</th></tr>" + "".join(_row(r) for r in rows) + "</table>")
    parts.append(f"<p><small>Sandbox: {e('; '.join(sandbox))}</small></p></body></html>")
    return "".join(parts)


def write(results: list, out: Path, sandbox: list[str]) -> None:
    """Write ``grades.csv`` and ``feedback/<student>.html`` into ``out``, replacing the folder."""
    out = out.resolve()
    fresh, old = out.with_name(out.name + ".new"), out.with_name(out.name + ".old")
    for stale in (fresh, old):
        stale.unlink() if stale.is_symlink() else shutil.rmtree(stale, ignore_errors=True)
    (fresh / "feedback").mkdir(parents=True)
    write_csv(results, fresh / "grades.csv")
    by_student = defaultdict(list)
    for r in results:
        by_student[r.student].append(r)
    for student, rows in by_student.items():
        (fresh / "feedback" / f"{student}.html").write_text(feedback_page(student, rows, sandbox), encoding="utf-8")
    if out.exists() or out.is_symlink():
        out.rename(old)
    fresh.rename(out)
    shutil.rmtree(old, ignore_errors=True)
