"""The user-facing texts stand alone: the README, the changelog, the documentation site's sources,
the crate READMEs and the Python package (docstrings, CLI and report texts) never send a reader to a
file outside the repository; they name the repository's own theory manual (docs/theory.md)."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OUTSIDE = ("MODEL.md", "INTERFACE.md", "../shared", "/work/shared")


def _texts():
    files = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "BENCHMARKS.md", ROOT / "mkdocs.yml", ROOT / "pyproject.toml",
             ROOT / "rust" / "tubdrum-core" / "README.md", ROOT / "rust" / "tubdrum" / "README.md"]
    files += sorted((ROOT / "docs").rglob("*.md")) + sorted((ROOT / "docs").glob("*.py"))
    files += sorted((ROOT / "python" / "tubdrum").rglob("*.py")) + sorted((ROOT / "python" / "tubdrum").rglob("*.toml"))
    files += [ROOT / "python" / "tubdrum" / "_core.pyi"]
    return [f for f in files if f.is_file()]


def test_the_list_of_texts_is_not_empty():
    names = {f.name for f in _texts()}
    assert {"README.md", "theory.md", "cli.py", "report.py", "firmware.py"} <= names


@pytest.mark.parametrize("path", _texts(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_reference_outside_the_repository(path):
    text = path.read_text(encoding="utf-8")
    for word in OUTSIDE:
        lines = [i + 1 for i, line in enumerate(text.splitlines()) if word in line]
        assert not lines, f"{path.relative_to(ROOT)} names {word!r} on line(s) {lines}"


def test_the_readme_picture_and_links_exist():
    """Every relative link and image of the README points to a file of the repository."""
    import re

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if not re.match(r"[a-z]+://", t)]
    assert any(t.endswith(".png") for t in local)
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, missing
