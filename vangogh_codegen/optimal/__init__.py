"""The most uniform stroke by optimal control (issue 14.1): the plan (``problem``), its replay in the
compiled hybrid simulation (``replay``). docs/OPTIMAL.md."""
