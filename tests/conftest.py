"""Session set-up shared by every test module."""

import pytest


@pytest.fixture(scope="session", autouse=True)
def _compiled_kernels():
    # On a fresh checkout numba compiles each kernel on its first call (seconds each); compiling
    # them here keeps that out of the planners' time limits in the tests that run solvers.
    from motionkit.planners.warmup import warm_up

    warm_up()
