"""``assemblyzoo bench NAME``: each benchmark is a CLI module (``assemblyzoo/cli/benches/``)
with ``configure`` and ``run`` over a library function in ``training/experiments/``; the CLI
builds one sub-parser per row of ``SUBCOMMANDS`` and imports only the module of the one run."""

from __future__ import annotations

import argparse
import importlib

#: name -> (module, one-line help). Add a benchmark by adding a row and a module.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "two-stage": (
        "assemblyzoo.cli.benches.two_stage",
        "seed B Ch. 3: two-stage vs no optimisation vs greedy (Tables 3.2-3.3)",
    ),
    "spia": (
        "assemblyzoo.cli.benches.spia",
        "seed B Ch. 5: baseline vs SPIA average vs SPIA top heuristic (Table 5.4)",
    ),
    "per-decision": ("assemblyzoo.cli.benches.per_decision",
                     "per-decision heuristic choice: rollout and a learned policy vs SBS / VBS "
                     "and the CP-SAT optimum (issue 14)"),
    "frontier": ("assemblyzoo.cli.benches.frontier",
                 "every leftover method on one quality-time frontier, per rung of the size "
                 "ladder (issue 22)"),
    "selection": ("assemblyzoo.cli.benches.selection",
                  "seed B Ch. 5: heuristic selection vs SBS / VBS (Tables 5.5-5.6)"),
    "envs": ("assemblyzoo.cli.benches.envs", "steps per second of every env"),
    "scenes": ("assemblyzoo.cli.benches.scenes", "MuJoCo scenes: speed, reach"),
    "mobility": (
        "assemblyzoo.cli.benches.mobility",
        "seed B Ch. 4: base placement, CitySplit and rail mobility, cost balance (§4.5)",
    ),
    "chair": ("assemblyzoo.cli.benches.chair",
              "seed A §V-A: chair grasp planning, Alg. 1 runs vs CP-SAT optimum (Fig. 5)"),
    "scaling": ("assemblyzoo.cli.benches.scaling",
                "seed A §V-B: Stairs-N / Grid-NxN scaling (Table I)"),
    "scale": ("assemblyzoo.cli.benches.scale",
              "two-stage and SPIA times on generated wings up to 16 robots, 20 000 holes"),
}

#: the parsed name of the benchmark (``args.bench``); the CLI configures only the one named
SUBCOMMAND_DEST = "bench"


def run(args: argparse.Namespace) -> int:
    return int(importlib.import_module(args._bench_module).run(args) or 0)
