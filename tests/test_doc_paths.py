"""Every repository path the documentation names exists: README.md,
docs/*.md, and the comments and docstrings of the tracked Rust, Python,
shell and TOML files. A path is a word that starts with one of the
repository's top-level source folders (`crates/`, `tests/`, `python/`,
`docs/`, `scripts/`, `fmu-*/`, `xtask/`, `modelDescription/`, `.ci/`); one
with a `*` must match at least one file; in a Rust file a path is also
looked up from its crate (`tests/...` in a crate's doc comment is that
crate's). Generated folders (`dist/`, `out/`, `target/`) are not checked:
they are not in a clone."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOP = r"(?:crates|tests|python|docs|scripts|fmu-[a-z*]+|xtask|modelDescription|\.ci)"
PATH = re.compile(r"(?<![\w./-])(" + TOP + r"/[A-Za-z0-9_./*-]*[A-Za-z0-9_*])")


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [ROOT / p for p in out]


def _documentation(path: Path) -> str:
    """What of ``path`` is prose: all of a Markdown or Python file (its
    docstrings and comments; Python code names no repository paths), the
    comment lines of the others."""
    text = path.read_text(encoding="utf-8")
    if path.suffix in (".md", ".py"):
        return text
    return "\n".join(line for line in text.splitlines()
                     if line.lstrip().startswith(("//", "#")))


def _crate_of(path: Path) -> Path:
    for parent in path.parents:
        if (parent / "Cargo.toml").exists():
            return parent
    return ROOT


def _exists(token: str, named_in: Path) -> bool:
    bases = [ROOT] + ([_crate_of(named_in)] if named_in.suffix == ".rs" else [])
    for base in bases:
        if "*" in token:
            if any(base.glob(token)):
                return True
        elif (base / token).exists():
            return True
    return False


def test_every_named_repository_path_exists():
    # This file names made-up paths on purpose (the test of the check).
    files = [f for f in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
                         *_tracked("*.rs", "*.py", "*.sh", "*.toml", ".ci/*")]
             if f.resolve() != Path(__file__).resolve()]
    assert len(files) > 50, "the tracked files were not found"
    missing = []
    for f in files:
        for m in PATH.finditer(_documentation(f)):
            token = m.group(1).rstrip(".")
            if not _exists(token, f):
                missing.append(f"{f.relative_to(ROOT)}: {token}")
    assert not missing, "paths named but not in the repository:\n" + "\n".join(missing)


def test_the_check_finds_a_missing_path(tmp_path):
    """The pattern and the lookup at work on a made-up file: a real path
    passes, a misspelt one and a glob that matches nothing do not."""
    doc = tmp_path / "note.md"
    doc.write_text("see `tests/test_doc_paths.py`, `tests/test_no_such_file.py` and "
                   "fmu-*/tests/nothing_here.rs.\n")
    found = [m.group(1).rstrip(".") for m in PATH.finditer(_documentation(doc))]
    assert found == ["tests/test_doc_paths.py", "tests/test_no_such_file.py",
                     "fmu-*/tests/nothing_here.rs"]
    assert [_exists(t, doc) for t in found] == [True, False, False]
