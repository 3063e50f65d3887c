"""``assemblyzoo dataset spia``: write a SPIA dataset (Parquet) for heuristic selection.

The one dataset pipeline (``training.backends.dataset.generate_dataset``, issue 15 item 1) on
the local or Ray backend. Bad options and a mismatched ``--resume`` raise ``UsageError``
(``error: ...``, exit 2, from ``cli.main``); each part recomputed or file ignored on resume is a
``warning:`` line on stderr; Ctrl-C says how many cases are safe and exits 130.
"""

from __future__ import annotations

import argparse
import sys

from assemblyzoo.cli.common import add_address_option, positive_int, rung_arg, seed_int
from assemblyzoo.columns import CH5_PROFILE_NAMES


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("kind", choices=["spia"], help="the dataset to generate")
    parser.add_argument("--profile", default="ch5-1", choices=CH5_PROFILE_NAMES,
                        help="failure profile set of the cases (seed B Table 5.1)")
    parser.add_argument("--cases", type=positive_int, default=1000,
                        help="leftover cases (rows)")
    parser.add_argument("--seed", type=seed_int, default=0,
                        help="dataset seed: case i uses case_seed(seed, i)")
    parser.add_argument("--rung", type=rung_arg, default="S", metavar="S|M|L|XL|pairs=P",
                        help="size-ladder rung of the cases (default S, the mock wing; "
                             "docs/wing-cell.md#size-ladder)")
    parser.add_argument("--out", required=True, help="the Parquet file to write")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the chunks run: local processes or a Ray cluster")
    add_address_option(parser)
    parser.add_argument("--workers", type=positive_int, default=1,
                        help="worker processes (local) or CPUs of a local Ray cluster")
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted run of the same options from its parts")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from assemblyzoo.cli import interrupted
    from assemblyzoo.cli.common import check_output_file, progress_enabled
    from assemblyzoo.envs.wing.ladder import parse_rung
    from assemblyzoo.errors import UsageError
    from assemblyzoo.progress import progress_bar
    from assemblyzoo.training.backends import make_backend
    from assemblyzoo.training.backends.dataset import (
        PartIssue,
        chunk_function,
        generate_dataset,
        parts_folder,
    )

    if args.address is not None and args.backend != "ray":
        raise UsageError("--address is for the ray backend", hint="add --backend ray")
    check_output_file(args.out, suffixes=(".parquet",))
    backend = make_backend(args.backend, args.workers, args.address)  # ray: an extra
    parts, done = parts_folder(args.out), [0]

    def tick(n: int) -> None:
        done[0] += n
        bar.update(n)

    def warn(issue: PartIssue) -> None:
        tqdm.write(f"warning: {issue}", file=sys.stderr)

    try:
        with progress_bar(total=args.cases, enabled=progress_enabled(args),
                          desc="spia dataset", unit="cases") as bar:
            frame = generate_dataset(args.profile, args.cases, args.seed, args.out, backend,
                                     args.resume, tick, on_issue=warn,
                                     chunk_fn=chunk_function(parse_rung(args.rung).cell_text))
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupted(exc):  # Ctrl-C, also inside compiled code (cli.interrupted)
            raise
        print(f"interrupted: {done[0]} of {args.cases} cases done in {parts}; rerun the same "
              f"command with --resume", file=sys.stderr)
        return 130
    finally:
        backend.close()
    if not args.quiet:
        print(f"{len(frame)} cases -> {args.out}")
    return 0
