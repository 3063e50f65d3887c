"""The command lines of the benches: argparse, ``--json`` and progress over the library
functions in ``training/experiments/`` (docs/cli.md#benchmarks)."""
