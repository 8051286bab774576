"""Every study chapter runs top to bottom (a papermill smoke run with small parameters).

Chapters 00-05 are executed and checked by nbval in ``make test``; the longer ensemble
chapters (06 onward) are run here with the reduced sizes of ``tests/chapter_smoke.yaml``
injected into their ``parameters`` cell, so a broken chapter fails the tests without the
full build's minutes.  The run happens in a temporary copy of ``book/`` next to the real
``parameters/`` (the chapters read ``../parameters``) and writes nothing into the repository.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vbi.files import read_yaml

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
SMOKE = read_yaml(ROOT / "tests" / "chapter_smoke.yaml") or {}
NBVAL_PREFIXES = tuple(f"{k:02d}_" for k in range(6))  # Makefile: NBVAL_NOTEBOOKS
STUDY_CHAPTERS = sorted(p.name for p in BOOK.glob("*.ipynb") if not p.name.startswith(NBVAL_PREFIXES))


def test_every_study_chapter_has_smoke_parameters():
    assert sorted(SMOKE) == STUDY_CHAPTERS


@pytest.mark.slow
@pytest.mark.parametrize("name", STUDY_CHAPTERS)
def test_chapter_runs(name, tmp_path):
    papermill = pytest.importorskip("papermill")
    work = tmp_path / "book"
    shutil.copytree(BOOK, work, ignore=shutil.ignore_patterns("_build", "*.ipynb_checkpoints"))
    (tmp_path / "parameters").symlink_to(ROOT / "parameters")
    out = tmp_path / f"out_{name}"
    papermill.execute_notebook(str(work / name), str(out), parameters=dict(SMOKE[name] or {}),
                               cwd=str(work), progress_bar=False, kernel_name="python3")
    assert out.exists()
