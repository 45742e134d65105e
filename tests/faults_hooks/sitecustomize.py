"""Loaded by every Python process of a test that puts this folder on PYTHONPATH (the sweep's spawned
workers too): with VANGOGH_TEST_KILL_ETA set, a sweep run whose ``canvas.eta`` override equals it
kills its own worker process with SIGKILL, every time (never the parent) (tests/test_faults_runs.py)."""

import os

_ETA = os.environ.get("VANGOGH_TEST_KILL_ETA")

if _ETA:
    import signal

    import vangogh_codegen.sweep as _sweep

    _real = _sweep._sweep_run

    def _sweep_run(base_toml, overrides):
        import multiprocessing

        if multiprocessing.parent_process() is not None and overrides.get("canvas.eta") == float(_ETA):
            os.kill(os.getpid(), signal.SIGKILL)
        return _real(base_toml, overrides)

    _sweep._sweep_run = _sweep_run
