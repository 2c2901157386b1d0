"""The hindsight bound's cases on Ray workers (``training.bound --ray``).

One task per case, one CPU each: a case is seconds to minutes of planning, far more than
a task costs. A task gets the case as plain data (id, scenario, seed, config) and builds
every env itself; its row is what the function it is given
(``training.analysis.bound.bound_case``, passed in so that this module imports no
command) returns in the serial run (the same planner seeds, so the same J bit for bit;
only the wall times differ), and the rows come back in the suite's order.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from auv_gym.suite import Suite
from training.distributed.session import ray_session


def bound_rows_ray(bound_case: Callable[..., dict[str, Any]], suite: Suite, base: str, planner: dict[str, Any],
                   scratch: bool, causal: tuple[str, ...], starts: tuple[str, ...], address: str | None = None,
                   num_cpus: int | None = None) -> list[dict[str, Any]]:
    """``bound_case`` of every case of ``suite`` as Ray tasks, in the suite's order."""
    with ray_session(address, num_cpus) as ray:
        task = ray.remote(num_cpus=1)(bound_case)
        refs = [task.remote(case, suite.env_id, base, planner, scratch, causal, starts) for case in suite.cases]
        return list(ray.get(refs))
