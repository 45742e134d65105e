"""``vangogh optimize``: plan the most uniform stroke (CasADi, IPOPT), replay it in the compiled
simulation, print and write the replayed run (docs/OPTIMAL.md).

    vangogh optimize [SCENARIO.toml] [--preset NAME] [--set key=value]... [--out DIR] [--json]
                     [--length-cm L] [--objective uniform|shortest] [--max-iter N] [--step-ms MS]
                     [--no-feedback]

``--json`` prints ``simulate --json``'s object of the replayed run plus ``solver_status``, ``iterations``,
``solve_time_s`` and the phi shares of the replay and of the scenario's own loops. Exit codes as every
command: 2 a bad option or scenario (checked before the work), 1 IPOPT failed (status, iteration, the
constraint violated most) or the replayed run did not finish.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from .common import (EXIT_FAILED, EXIT_OK, UsageError, checked_out, error, human, json_default, log,
                     scenario_arguments, scenario_from_args, write_failed, write_run)


def _cmd_optimize(args: argparse.Namespace) -> int:
    from vangogh_codegen.optimal.problem import OcpOptions, OptimalError, Problem, SolveFailed
    from vangogh_codegen.optimal.replay import ReplayOptions
    from vangogh_codegen.optimal.run import PHI_FIGURE, TRAJECTORY_CSV, optimize_stroke

    scenario = scenario_from_args(args)
    fields: dict[str, Any] = {"objective": args.objective}
    for name in ("length_cm", "max_iter", "step_ms"):
        if getattr(args, name) is not None:
            fields[name] = getattr(args, name)
    try:
        options = OcpOptions(**fields).checked()
        replay_options = ReplayOptions(feedback=not args.no_feedback).checked()
        Problem(scenario, options)  # a length out of reach: before any work
    except OptimalError as exc:
        raise UsageError(str(exc).removeprefix("optimize: ")) from None
    out = checked_out(args.out) if args.out is not None else None
    try:
        run = optimize_stroke(scenario, options, replay_options)
    except SolveFailed as exc:
        error(f"{scenario.name}: {str(exc).removeprefix('optimize: ')}")
        return EXIT_FAILED
    except OptimalError as exc:  # the warm-start run off the mode sequence
        error(f"{scenario.name}: {str(exc).removeprefix('optimize: ')}")
        return EXIT_FAILED
    result = run.replayed
    summary = run.summary()
    if args.json:
        print(json.dumps({**result.to_json_dict(), **summary}, default=json_default))
    else:
        shares = summary["phi_share_within"]
        pid = summary["pid_phi_share_within"]
        print(human(scenario, result))
        print(f"solver: {summary['solver_status']}, {summary['iterations']} iterations, "
              f"{summary['solve_time_s']:.2f} s")
        print("phi within (share of the length): " + ", ".join(
            f"{b}: {100 * shares[b]:.2f} % (PID {100 * pid[b]:.2f} %)" for b in shares))
    if out is not None:
        from vangogh_codegen.results.atomic import staged_folder

        write_run(result, out, plot=False)
        try:
            with staged_folder(out, owned=(TRAJECTORY_CSV, PHI_FIGURE)) as staged:
                run.write_trajectory(staged / TRAJECTORY_CSV)
                run.write_figure(staged / PHI_FIGURE)
        except OSError as exc:
            raise write_failed(out, exc) from None
        log.debug("wrote the replayed run, %s and %s into %s", TRAJECTORY_CSV, PHI_FIGURE, out)
    if not result.ok:
        error(f"{scenario.name}: the replayed run did not finish (status {result.status}): {result.message}")
        return EXIT_FAILED
    return EXIT_OK


def register(sub: Any) -> None:
    p = sub.add_parser("optimize", help="plan the most uniform stroke (IPOPT) and replay it in the compiled "
                       "simulation")
    scenario_arguments(p, "override a key, in the thesis's units (repeatable), e.g. --set canvas.eta=0.3")
    p.add_argument("--out", metavar="DIR", help="write the replayed run (as simulate), optimal_trajectory.csv "
                   "and fig_phi_optimal.png here")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--length-cm", type=float, metavar="L",
                   help="a target stroke length (cm): phi's setpoint becomes the paint over that length")
    p.add_argument("--objective", choices=("uniform", "shortest"), default="uniform",
                   help="uniform (default): phi's deviation and the torque rate; shortest: also the time")
    p.add_argument("--max-iter", type=int, metavar="N", help="IPOPT's iteration limit (default 500)")
    p.add_argument("--step-ms", type=float, metavar="MS", help="the plan's RK4 step (default 10 ms)")
    p.add_argument("--no-feedback", action="store_true",
                   help="replay the torques alone (no tracking feedback around the plan)")
    p.set_defaults(func=_cmd_optimize)
