"""Command line: ``python -m auv_gym.papers a --out DIR [--kappa K] [--dead-zone wide] [--video]`` and
``python -m auv_gym.papers b --out DIR [--video]``."""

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
    a.add_argument("--video", action="store_true", help="also write paper_a_example4.mp4 (CT + AFTC + DZC, side view)")
    b = sub.add_parser("b", help="Paper B: SMC and AFSMC, 4-DOF ROV with thruster dead zones (Cases 1 and 2)")
    b.add_argument("--out", type=Path, required=True, help="output folder (created)")
    b.add_argument("--csv-every", type=int, default=10, help="write every N-th 1 kHz sample to the CSVs")
    b.add_argument("--duration-scale", type=float, default=1.0, help="shorten the cases (smoke tests)")
    b.add_argument("--video", action="store_true", help="also write paper_b_case{1,2}_afsmc.mp4 (AFSMC, top view)")
    args = parser.parse_args(argv)
    if args.paper == "a":
        from auv_gym.papers.paper_a import reproduce

        report = reproduce(
            args.out, kappa=args.kappa, dead_zone=args.dead_zone, duration=args.duration, csv_every=args.csv_every
        )
        print(report)
        if args.video:
            from auv_gym.papers.paper_a import example_config
            from auv_gym.render import controller_video

            config = example_config(args.kappa, args.dead_zone)
            video = args.out / "paper_a_example4.mp4"
            print(controller_video("AUVDepth-v0", "ct-aftc-dzc", video, scenario="paper", episode_time=args.duration,
                                   **config))
    if args.paper == "b":
        from auv_gym.papers.paper_b import reproduce as reproduce_b

        print(reproduce_b(args.out, csv_every=args.csv_every, duration_scale=args.duration_scale))
        if args.video:
            from auv_gym import default_config
            from auv_gym.papers.paper_b import CASES
            from auv_gym.render import controller_video

            for case in CASES:
                duration = default_config("ROVPositioning-v0", case)["episode_time"] * args.duration_scale
                video = args.out / f"paper_b_{case}_afsmc.mp4"
                print(controller_video("ROVPositioning-v0", "afsmc", video, scenario=case, episode_time=duration))
    return 0


if __name__ == "__main__":
    sys.exit(main())
