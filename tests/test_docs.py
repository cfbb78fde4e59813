"""Documentation coverage: every public function and class of twolink is documented, with its arguments
and a runnable example, and every module appears in the book's API reference."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import twolink

ROOT = Path(__file__).resolve().parents[1]
MODULES = sorted(m.name for m in pkgutil.iter_modules(twolink.__path__) if not m.name.startswith("_"))


def public_objects():
    for name in MODULES:
        mod = importlib.import_module(f"twolink.{name}")
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"twolink.{name}.{attr}", obj


def documented_names(doc: str) -> set[str]:
    """Names listed in the numpydoc Parameters / Attributes sections (``name : type`` or ``a, b``)."""
    names, in_section, lines = set(), False, doc.splitlines()
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if nxt.startswith("---"):
            in_section = line.strip() in ("Parameters", "Attributes", "Other Parameters")
            continue
        if in_section and line and not line[0].isspace() and not line.startswith("---"):
            names |= {n.strip().lstrip("*") for n in line.split(":")[0].split(",")}
    return names


@pytest.mark.parametrize("qualname, obj", list(public_objects()), ids=lambda v: v if isinstance(v, str) else "")
def test_public_api_is_documented(qualname, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{qualname} has no docstring"
    if inspect.isclass(obj) and issubclass(obj, Exception):
        return
    target = obj.__init__ if inspect.isclass(obj) and "__init__" in obj.__dict__ else obj
    params = [p for p in inspect.signature(target).parameters if p not in ("self", "cls", "args", "kwargs")]
    if inspect.isclass(obj) and "__init__" not in obj.__dict__:  # dataclass: its fields are its arguments
        params = [p for p in inspect.signature(obj).parameters]
    missing = [p for p in params if p not in documented_names(doc)]
    assert not missing, f"{qualname}: arguments not documented: {missing}"
    assert "Examples" in doc and ">>>" in doc, f"{qualname}: no runnable Examples section"


def test_every_module_is_in_the_api_reference():
    api = (ROOT / "book" / "api.md").read_text()
    missing = [m for m in MODULES if f"automodule:: twolink.{m}" not in api]
    assert not missing, f"add to book/api.md: {missing}"
