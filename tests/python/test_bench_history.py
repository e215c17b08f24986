"""bench/history.py: tables parsed from a benchmark's output, records appended
atomically, and the last two runs compared cell by cell."""
from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("bench_history", ROOT / "bench" / "history.py")
history = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(history)

# A fake benchmark: prints a comment and a table whose times scale with its argument.
FAKE = """
import sys
f = float(sys.argv[1])
print("# fake bench, load 0.1")
print("| march | steps | render ms | rel. L2 |")
print("|---|---|---|---|")
print(f"| uniform | 8 | {10 * f:.1f} | 1.0e-2 |")
print(f"| adaptive | 8 | {5 * f:.1f} (first <= 1%) | 3.0e-3 |")
"""


@pytest.fixture()
def fake(tmp_path):
    p = tmp_path / "fake_bench.py"
    p.write_text(FAKE)
    return p


def test_parse_tables_reads_header_rows_and_notes():
    t = history.parse_tables("# a note\n| a | b |\n|---|---|\n| x | 1.5 |\n| y | 2e3 |\ntrailing\n")
    assert len(t) == 1
    assert t[0]["header"] == ["a", "b"] and t[0]["rows"] == [["x", "1.5"], ["y", "2e3"]]
    assert t[0]["notes"] == ["a note"]
    assert history.parse_number("12.5 (first <= 1%)") == 12.5
    assert history.parse_number("1.3x") == 1.3
    assert history.parse_number("old") is None


def test_record_twice_and_compare_gives_ratios(tmp_path, fake, capsys):
    h = tmp_path / "sub" / "hist.jsonl"
    for factor in ("1", "1.5"):
        assert history.main(["record", "--history", str(h), "--", sys.executable, str(fake), factor]) == 0
    recs = history.read_history(h)
    assert len(recs) == 2 and recs[0]["tables"][0]["rows"][0] == ["uniform", "8", "10.0", "1.0e-2"]
    # The commands differ in their argument, so compare refuses to pair them...
    assert history.main(["compare", "--history", str(h)]) == 2
    # ...and pairs two runs of the same command.
    assert history.main(["record", "--history", str(h), "--", sys.executable, str(fake), "1.5"]) == 0
    recs = history.read_history(h)
    text, flagged = history.compare([recs[0] | {"command": recs[2]["command"]}, recs[2]], 0.1)
    assert "render ms 10.0 -> 15.0 (1.500!)" in text
    assert "render ms 5.0 (first <= 1%) -> 7.5 (first <= 1%) (1.500!)" in text
    assert flagged == 2  # rel. L2 unchanged: not listed
    capsys.readouterr()
    assert history.main(["compare", "--history", str(h), "--strict"]) == 0  # 1.5 vs 1.5: nothing changed


def test_failed_or_tableless_command_records_nothing(tmp_path):
    h = tmp_path / "hist.jsonl"
    assert history.main(["record", "--history", str(h), "--", sys.executable, "-c", "raise SystemExit(3)"]) == 2
    assert history.main(["record", "--history", str(h), "--", sys.executable, "-c", "print('no table')"]) == 2
    assert history.main(["record", "--history", str(h), "--", str(tmp_path / "missing")]) == 2
    assert not h.exists()


def test_bad_history_is_refused_and_left_whole(tmp_path, fake):
    h = tmp_path / "hist.jsonl"
    h.write_text('{"bench": "x"}\nnot json\n')
    with pytest.raises(history.HistoryError, match=r"hist.jsonl:2"):
        history.read_history(h)
    d = tmp_path / "dir"
    d.mkdir()
    assert history.main(["record", "--history", str(d), "--", sys.executable, str(fake), "1"]) == 2
    assert history.main(["compare", "--history", str(d)]) == 2


def test_append_is_atomic_on_failure(tmp_path, monkeypatch):
    h = tmp_path / "hist.jsonl"
    history.append_record(h, {"a": 1})
    before = h.read_bytes()

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError):
        history.append_record(h, {"a": 2})
    assert h.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["hist.jsonl"]  # no temporary left behind
    assert json.loads(before) == {"a": 1}
