"""The same comparison on a dask LocalCluster gives the local run's statuses and solutions."""

from __future__ import annotations

import pytest
import test_compare_probe as probe
from motionkit.problems.compare import resolve_inputs, run_comparison


@pytest.fixture(scope="module", autouse=True)
def probe_planners():
    probe.register()
    yield
    probe.unregister()


def test_local_cluster_matches_the_local_pool(tmp_path):
    p1 = probe.write_problem(tmp_path, "alpha", [{"id": "probe.ok", "options": {"jitter": 0.2}},
                                                 {"id": "probe.raise"}])
    p2 = probe.write_problem(tmp_path, "beta", [{"id": "probe.ok", "options": {"points": 6}},
                                                {"id": "probe.exit"}], seed=3)
    suite = resolve_inputs([p1, p2])
    kw = dict(repeat=2, progress=False, report=False, imports=(probe.PROBE_PLUGIN,))
    local = run_comparison(suite, tmp_path / "local", workers=2, **kw)
    remote = run_comparison(suite, tmp_path / "dask", workers=2, dask="local", **kw)
    assert remote.executor == "dask:local" and remote.workers == 2
    assert set(local.records) == set(remote.records) and len(local.records) == 8
    # the runs really ran in the cluster's worker processes, not here
    assert {r["run"]["worker_pid"] for r in remote.records.values()}.isdisjoint(
        {r["run"]["worker_pid"] for r in local.records.values()})
    for key, rec in local.records.items():
        other = remote.records[key]
        assert other["status"] == rec["status"], key
        assert other["solution"] == rec["solution"], key
        assert other["stats"] == rec["stats"], key
    statuses = {k.split("__")[1]: r["status"] for k, r in remote.records.items()}
    assert statuses == {"probe.ok": "solved", "probe.raise": "error", "probe.exit": "error"}


def test_a_scheduler_address_runs_the_same_comparison(tmp_path):
    from dask.distributed import LocalCluster

    path = probe.write_problem(tmp_path, "gamma", [{"id": "probe.ok", "options": {"jitter": 0.3}}], seed=11)
    suite = resolve_inputs([path])
    kw = dict(repeat=3, progress=False, report=False, imports=(probe.PROBE_PLUGIN,))
    local = run_comparison(suite, tmp_path / "local", **kw)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster:
        remote = run_comparison(suite, tmp_path / "remote", dask=cluster.scheduler_address, **kw)
    assert remote.executor == f"dask:{cluster.scheduler_address}"
    assert {k: r["solution"] for k, r in remote.records.items()} == {k: r["solution"] for k, r in local.records.items()}
    assert sorted(r["seed"] for r in remote.records.values()) == [11, 12, 13]


def test_an_unreachable_scheduler_is_a_clear_error():
    from motionkit.problems.executor import DaskExecutor, ExecutorConnectError

    with pytest.raises(ExecutorConnectError, match="cannot connect to the dask scheduler at 'tcp://127.0.0.1:1'"):
        DaskExecutor("tcp://127.0.0.1:1", connect_timeout_s=1.0)
