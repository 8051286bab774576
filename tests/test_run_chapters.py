"""book/run_chapters.py: the chapters executed side by side into the jupyter cache the build reads."""
import sys
from pathlib import Path

import nbformat
import pytest
from jupyter_cache import get_cache

ROOT = Path(__file__).resolve().parents[1]
# importable by name: the worker processes (spawned) unpickle its functions by module name
sys.path.insert(0, str(ROOT / "book"))
import run_chapters  # noqa: E402


def _notebook(path: Path, *sources: str) -> None:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in sources])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)


def _book(tmp_path: Path, schedule: str) -> Path:
    book = tmp_path / "book"
    book.mkdir()
    (book / "_config.yml").write_text("execute:\n  execute_notebooks: cache\n  timeout: 120\n")
    (book / "schedule.yml").write_text(schedule)
    return book


def test_the_books_schedule_lists_every_chapter_once():
    phases = run_chapters.load_schedule(ROOT / "book" / "schedule.yml", ROOT / "book")
    listed = [p.name for _, paths in phases for p in paths]
    assert sorted(listed) == sorted(p.name for p in (ROOT / "book").glob("[0-9][0-9]_*.ipynb"))
    # chapter 6 writes the records 7, 9 and 10 read; 11 reads the summaries of 7-10
    order = {name: i for i, name in enumerate(listed)}
    assert order["06_monte_carlo.ipynb"] < min(order[f"{c}.ipynb"] for c in
                                               ("07_parking_duration", "09_sensors", "10_damage"))
    assert order["11_conclusions.ipynb"] == len(listed) - 1
    # the chapters that fan out over every core never share a phase with one another
    pools = {f"{c}.ipynb" for c in ("06_monte_carlo", "07_parking_duration", "10_damage")}
    assert all(sum(p.name in pools for p in paths) <= 1 or jobs == 1 for jobs, paths in phases)


@pytest.mark.parametrize("text, message", [
    ("phases: []\n", "'phases' must be a non-empty list"),
    ("phases:\n  - {jobs: 0, notebooks: [a]}\n", "phases[0].jobs = 0: must be an integer >= 1"),
    ("phases:\n  - {jobs: 1, notebooks: [missing]}\n", "'missing' is not a notebook"),
    ("phases:\n  - {jobs: 1, notebooks: [a]}\n  - {jobs: 1, notebooks: [a]}\n", "'a' is listed twice"),
    ("phases:\n  - {jobs: 1, notebook: [a]}\n", "exactly the keys 'jobs' and 'notebooks'"),
])
def test_a_bad_schedule_is_one_message_and_exit_2(tmp_path, capsys, text, message):
    book = _book(tmp_path, text)
    _notebook(book / "a.ipynb", "1")
    assert run_chapters.main(["--book", str(book)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("run_chapters: error: ") and message in err and err.count("\n") == 1


def test_chapters_run_side_by_side_into_the_cache_and_only_once(tmp_path, capsys):
    book = _book(tmp_path, "phases:\n  - {jobs: 2, notebooks: [a, b]}\n  - {jobs: 1, notebooks: [c]}\n")
    _notebook(book / "a.ipynb", "import os\nprint('a ran in', os.path.basename(os.getcwd()))")
    _notebook(book / "b.ipynb", "print(6 * 7)")
    _notebook(book / "c.ipynb", "raise ValueError('c fails')")
    assert run_chapters.main(["--book", str(book)]) == 1          # c failed
    out, err = capsys.readouterr()
    assert "a executed" in out and "b executed" in out and "failed: c" in out
    assert "c failed" in err and "ValueError" in err
    cache = get_cache(str(book / "_build" / ".jupyter_cache"))
    for name, text in (("a", "a ran in book"), ("b", "42")):
        _, merged = cache.merge_match_into_notebook(nbformat.read(book / f"{name}.ipynb", as_version=4))
        assert merged.cells[0].outputs[0]["text"].strip() == text   # executed in the book's directory
    with pytest.raises(KeyError):
        cache.match_cache_notebook(nbformat.read(book / "c.ipynb", as_version=4))
    # a second run executes only what is missing (c, which fails again)
    _notebook(book / "c.ipynb", "print('fixed')")
    assert run_chapters.main(["--book", str(book)]) == 0
    out = capsys.readouterr().out
    assert "1 chapter(s), 1 at a time: c" in out and "a executed" not in out
