"""The library against its regression baseline: a change in any solver's answer fails here.

After an intended change, bless it with ``motionkit regress builtin --update`` (and commit
problems/baselines/builtin.json); the command shows what changed.
"""

from __future__ import annotations

import json

from motionkit.problems.regress import BASELINE_FORMAT, baselines_root, cli_main


def test_the_builtin_baseline_is_a_readable_file_covering_the_suite():
    doc = json.loads((baselines_root() / "builtin.json").read_text())
    assert doc["format"] == BASELINE_FORMAT and doc["suite"] == "builtin"
    assert doc["runs"]
    for key, entry in doc["runs"].items():
        assert key == f"{entry['problem']} | {entry['planner']} | seed {entry['seed']}"
        assert entry["status"] in ("solved", "failed", "infeasible", "timeout", "error")
        assert (entry["solution_hash"] is not None) == (entry["deterministic"] and entry["bit_exact"])


def test_the_library_matches_its_baseline(capsys):
    rc = cli_main(["builtin", "--workers", "2", "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0, out
