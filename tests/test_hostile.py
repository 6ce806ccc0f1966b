"""The hostile corpus: odd and malicious problem files run through the CLI in subprocesses.

``tests/hostile/expected.yaml`` is the specification: each file either exits 2 with a one-line
``motionkit: error:`` message naming the file and the field (``field``), or exits 1 with every
run ending in a documented status (``status``, e.g. ``timeout`` for a loop stopped at the time
limit). Every run must end within ``WALL_LIMIT_S`` and peak below ``RSS_LIMIT_BYTES``: the kernel's
peak RSS of the CLI process, reported by a small wrapper process that starts it (a child forked
straight from this large test process would count the pages it shares with it until exec).
The files run two at a time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

HOSTILE = Path(__file__).resolve().parent / "hostile"
EXPECTED: dict[str, dict] = yaml.safe_load((HOSTILE / "expected.yaml").read_text())
WALL_LIMIT_S = 10.0
RSS_LIMIT_BYTES = 1 << 30
KINDS = {"ik", "trajectory", "cspace", "mobile_plan", "arm_plan"}
CLASSES = {"numbers", "nan_inf", "options", "limits", "semantics", "yaml", "sizes"}
_CLI = "import sys; from motionkit.problems.cli import main; sys.exit(main())"
# argv: RSS_FILE CMD...: runs CMD, writes its peak RSS (KiB, ru_maxrss on Linux), exits with its status
_WRAPPER = (
    "import resource, subprocess, sys\n"
    "code = subprocess.run(sys.argv[2:]).returncode\n"
    "open(sys.argv[1], 'w').write(str(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss))\n"
    "sys.exit(code)\n"
)


@dataclass
class Outcome:
    code: int | None  # None: killed at the wall limit
    stdout: str
    stderr: str
    wall_s: float
    max_rss_bytes: int
    results: list | None


def _run(name: str) -> Outcome:
    """``motionkit solve FILE --out JSON`` in a child process, killed after WALL_LIMIT_S."""
    with tempfile.TemporaryDirectory() as tmp:
        out_json = Path(tmp) / "results.json"
        with open(Path(tmp) / "out", "w+") as out, open(Path(tmp) / "err", "w+") as err:
            t0 = time.perf_counter()
            rss_file = Path(tmp) / "max_rss_kib"
            cli = [sys.executable, "-c", _CLI, "solve", str(HOSTILE / name), "--out", str(out_json)]
            proc = subprocess.Popen([sys.executable, "-c", _WRAPPER, str(rss_file), *cli], stdout=out, stderr=err,
                                    start_new_session=True)
            try:
                code: int | None = proc.wait(timeout=WALL_LIMIT_S)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                code = None
            wall = time.perf_counter() - t0
            out.seek(0)
            err.seek(0)
            results = json.loads(out_json.read_text()) if out_json.exists() else None
            rss = int(rss_file.read_text()) * 1024 if rss_file.exists() else 0
            return Outcome(code, out.read(), err.read(), wall, rss, results)


@pytest.fixture(scope="module")
def outcomes() -> dict[str, Outcome]:
    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(EXPECTED, pool.map(_run, EXPECTED), strict=True))


def test_corpus_and_table_agree():
    files = {p.name for p in HOSTILE.glob("*.yaml")} - {"expected.yaml"}
    assert files == set(EXPECTED), (sorted(files - set(EXPECTED)), sorted(set(EXPECTED) - files))
    assert len(files) >= 60
    assert {e["kind"] for e in EXPECTED.values()} == KINDS
    assert {e["class"] for e in EXPECTED.values()} == CLASSES
    for name, e in EXPECTED.items():
        text = (HOSTILE / name).read_text()
        assert text.startswith(f"# hostile ({e['class']}): "), f"{name} must say its class and case on line 1"
        assert e["exit"] in (1, 2) and (("field" in e) == (e["exit"] == 2)) and (("status" in e) == (e["exit"] == 1))


def _skip_unless_needed_feature(name: str, e: dict) -> None:
    """A case that tests another branch's feature runs once the planner refuses the value in-process."""
    if "needs" not in e:
        return
    from motionkit.problems.errors import ProblemError
    from motionkit.problems.loader import load_problem

    try:
        load_problem(HOSTILE / name)
    except ProblemError:
        return
    pytest.skip(f"{name}: needs {e['needs']} (not on this branch)")


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_hostile_file(outcomes, name):
    e = EXPECTED[name]
    _skip_unless_needed_feature(name, e)
    o = outcomes[name]
    assert o.code is not None, f"{name}: still running after {WALL_LIMIT_S} s (killed)"
    assert o.max_rss_bytes > 0, f"{name}: no peak RSS reported"
    assert "Traceback" not in o.stderr, o.stderr
    assert o.wall_s <= WALL_LIMIT_S
    assert o.max_rss_bytes <= RSS_LIMIT_BYTES, f"{name}: peak RSS {o.max_rss_bytes / 2**20:.0f} MiB"
    assert o.code == e["exit"], (name, o.code, o.stdout[-500:], o.stderr[-500:])
    if e["exit"] == 2:
        lines = o.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("motionkit: error: "), o.stderr
        assert name in lines[0] and e["field"] in lines[0], (e["field"], lines[0])
        assert len(lines[0]) < 600
    else:
        assert o.results, f"{name}: no results written"
        assert {r["status"] for r in o.results} == {e["status"]}, [(r["status"], r["message"]) for r in o.results]


def test_the_rss_wrapper_measures_the_child_not_this_process(tmp_path):
    # truth: a child that touches 300 MiB peaks above it; an idle one stays far below, however big
    # the test process is
    ballast = bytearray(400 * 2**20)  # this process grows; the measurement must not see it
    peaks = []
    for code in ("b = bytearray(300 * 2**20)", "pass"):
        rss_file = tmp_path / "rss"
        subprocess.run([sys.executable, "-c", _WRAPPER, str(rss_file), sys.executable, "-c", code], check=True)
        peaks.append(int(rss_file.read_text()) * 1024)
    del ballast
    assert peaks[0] >= 300 * 2**20 and peaks[1] < 100 * 2**20, peaks
