"""Command line: ``python -m auv_gym.papers a --out DIR [--kappa K] [--dead-zone wide]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m auv_gym.papers", description=__doc__)
    sub = parser.add_subparsers(dest="paper", required=True)
    a = sub.add_parser("a", help="Paper A: CT + adaptive fuzzy compensators, REMUS depth control (Examples 1-4)")
    a.add_argument("--out", type=Path, required=True, help="output folder (created)")
    a.add_argument("--kappa", type=float, default=None, help="leakage of the dead-zone adaptive law (paper: 0.2)")
    a.add_argument(
        "--dead-zone", choices=["narrow", "wide"], default="narrow", help="EQUATIONS.md A.2 widths (default narrow)"
    )
    a.add_argument("--duration", type=float, default=20.0, help="simulated seconds (default 20)")
    a.add_argument("--csv-every", type=int, default=1, help="write every N-th 1 kHz sample to the CSVs")
    args = parser.parse_args(argv)
    if args.paper == "a":
        from auv_gym.papers.paper_a import reproduce

        report = reproduce(
            args.out, kappa=args.kappa, dead_zone=args.dead_zone, duration=args.duration, csv_every=args.csv_every
        )
        print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
