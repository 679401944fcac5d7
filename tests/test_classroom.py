"""The load test's short version: 10 browser-less students for 30 s on a real server process, tabs closing
mid-run; no error, and once they have left nothing of theirs is held (benchmarks/classroom.py has the full one)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import classroom  # noqa: E402

pytestmark = pytest.mark.slow


def test_ten_students_for_20_seconds(tmp_path):
    f = classroom.main(["--students", "10", "--minutes", "0.33", "--period", "3", "--vanish", "3",
                        "--json", str(tmp_path / "classroom.json")])
    assert f["errors"] == []
    assert f["vanished"] >= 3, "tabs that just closed mid-run are part of the test"
    assert f["latency_dp"]["n"] >= 15 and f["latency_other"]["n"] >= 15
    assert f["latency_dp"]["max_s"] < 5.0, "every change answered, the DP lessons' within seconds"
    # After every student left: no thread, worker process or memory of theirs held (the start is measured after a
    # warm-up class, when the pools and caches have grown; the margin is for the allocator keeping freed pages).
    assert f["threads"]["after"] <= f["threads"]["start"] + 4, f["threads"]
    assert f["worker_processes"]["after"] == f["worker_processes"]["start"]
    assert f["memory_mib"]["after"] < f["memory_mib"]["start"] + 150, f["memory_mib"]
