"""Loaded by every Python process of a test that puts this folder on PYTHONPATH (the sweep's spawned
workers too): with VANGOGH_TEST_KILL_ETA set, a sweep run whose ``canvas.eta`` override equals it
kills its own worker process with SIGKILL, every time (never the parent), whether it runs alone
(``_sweep_run``) or in a chunk run at once (``_sweep_runs``) (tests/test_faults_runs.py)."""

import os

_ETA = os.environ.get("VANGOGH_TEST_KILL_ETA")

if _ETA:
    import signal

    import vangogh_codegen.sweep as _sweep

    _real, _real_many = _sweep._sweep_run, _sweep._sweep_runs

    def _kill_for(overrides):
        import multiprocessing

        if multiprocessing.parent_process() is not None and overrides.get("canvas.eta") == float(_ETA):
            os.kill(os.getpid(), signal.SIGKILL)

    def _sweep_run(base_toml, overrides):
        _kill_for(overrides)
        return _real(base_toml, overrides)

    def _sweep_runs(base_toml, many):
        for overrides in many:
            _kill_for(overrides)
        return _real_many(base_toml, many)

    _sweep._sweep_run, _sweep._sweep_runs = _sweep_run, _sweep_runs
