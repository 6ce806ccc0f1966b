"""The kernel cache check that lets ``motionkit solve`` compile once on a fresh install, outside any
planner's time limit. Truth: the numba cache index files on disk after the session's warm-up."""

from __future__ import annotations

import re
from pathlib import Path

from motionkit.planners import warmup


def test_the_cache_is_present_after_the_warm_up_and_missing_for_an_uncompiled_module(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = Path(warmup.__file__).resolve().parent
    for rel in warmup.KERNEL_MODULES:  # every listed module exists and holds cached kernels
        module = root / rel
        assert module.is_file() and "cache=True" in module.read_text()
    assert warmup.kernel_cache_present()  # conftest warmed every kernel up
    monkeypatch.setattr(warmup, "KERNEL_MODULES", (*warmup.KERNEL_MODULES, "registry.py"))
    assert not warmup.kernel_cache_present()  # registry.py has no kernels, so no cache index
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/nonexistent")
    assert warmup.kernel_cache_present()  # a cache elsewhere is taken on trust


def test_every_module_with_cached_kernels_is_listed():
    root = Path(warmup.__file__).resolve().parent
    cached = {str(p.relative_to(root)) for p in root.rglob("*.py") if re.search(r"njit\(cache=True", p.read_text())}
    assert cached == set(warmup.KERNEL_MODULES)
