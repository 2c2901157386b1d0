"""Write a video of a policy on one case of a benchmark suite.

    python -m training.video --env AUVDepth-v0 --suite depth-test-v1 --case paper-a \\
        --policy ct-aftc-dzc --out videos/paper-a_ct-aftc-dzc.mp4
    python -m training.video --suite depth-test-v1 --case depth-test-v1-003 \\
        --policy training/pretrained/residual-s0 --out videos/residual-s0.mp4
    python -m training.video --env ROVPositioning-v0 --case paper-b-case1 --policy afsmc --out case1.mp4

``--policy`` is a classical controller name (run alone: the residual env with a zero
residual, :class:`auv_gym.baselines.BaseControllerPolicy`) or a PPO run folder as
written by ``training.train`` (its validation-selected model unless ``--final``), loaded
like ``training.compare`` does. The episode is the case's (same plant, dead zone,
disturbance and seed as in the comparison), one frame per agent step (20 fps, real time).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from auv_gym.baselines import BaseControllerPolicy
from auv_gym.render import write_video
from auv_gym.suite import Case, load_suite
from training.evaluation.policies import LearnedPolicy

DEFAULT_SUITES = {"AUVDepth-v0": "depth-test-v1", "ROVPositioning-v0": "rov-test-v1"}


def find_case(suite_name: str | Path, case_id: str | None, env_id: str | None) -> tuple[str, Case]:
    """The suite's env id and its case ``case_id`` (the first case when None)."""
    suite = load_suite(suite_name)
    if env_id is not None and env_id != suite.env_id:
        raise ValueError(f"suite {suite.name!r} is for {suite.env_id}, not {env_id}")
    if case_id is None:
        return suite.env_id, suite.cases[0]
    for case in suite.cases:
        if case.id == case_id:
            return suite.env_id, case
    known = ", ".join(c.id for c in suite.cases)
    raise ValueError(f"suite {suite.name!r} has no case {case_id!r}; cases: {known}")


def load_policy(spec: str, env_id: str, best: bool = True) -> tuple[str, dict[str, Any], Any]:
    """``(label, env keywords, act(obs))`` of a classical controller name or a PPO run folder."""
    if Path(spec).is_dir():
        ppo = LearnedPolicy(Path(spec).name, Path(spec), best=best)
        return f"PPO {Path(spec).name}", dict(ppo.env_kwargs), ppo.act
    classical = BaseControllerPolicy(spec, env_id=env_id)
    return f"{spec} (zero residual)", classical.env_kwargs(), lambda obs: classical.predict(obs)[0]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.video", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default=None, help="env id (default: the suite's); checked against the suite")
    p.add_argument("--suite", default=None, help="shipped suite name or a suite JSON file "
                   f"(default per env: {DEFAULT_SUITES})")
    p.add_argument("--case", default=None, help="case id (default: the suite's first case)")
    p.add_argument("--policy", required=True, help="classical controller name or PPO run folder")
    p.add_argument("--final", action="store_true", help="PPO: use the final model instead of the best one")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the case's)")
    p.add_argument("--out", type=Path, required=True, help="video file (.mp4)")
    args = p.parse_args(argv)
    suite = args.suite or DEFAULT_SUITES.get(args.env or "AUVDepth-v0")
    if suite is None:
        p.error(f"no default suite for {args.env}; pass --suite")
    try:
        env_id, case = find_case(suite, args.case, args.env)
        label, kwargs, act = load_policy(args.policy, env_id, best=not args.final)
    except ValueError as exc:  # unknown suite, case or controller (ConfigError is a ValueError)
        p.error(str(exc))
    if args.duration is not None:
        kwargs["episode_time"] = args.duration
    env = case.make_env(env_id, render_mode="rgb_array", **kwargs)
    try:
        result = write_video(env, act, args.out, seed=case.seed, caption=f"{label}, case {case.id}")
    finally:
        env.close()
    print(f"wrote {result['path']}: {result['frames']} frames ({result['seconds']:.1f} s), "
          f"return {result['return']:.2f}, termination {result['termination']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
