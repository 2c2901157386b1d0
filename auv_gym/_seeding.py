"""How a Gymnasium seed becomes the Rust master seed, in one place, so the env,
the standalone simulation and (later) the batch all agree."""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding


def master_seed(np_random: np.random.Generator) -> int:
    """The 63-bit master seed of the Rust seed sequence, drawn from ``np_random``."""
    return int(np_random.integers(0, 2**63))


def master_seed_of(seed: int | None) -> int:
    """The master seed ``env.reset(seed=seed)`` gives the Rust core."""
    rng, _ = seeding.np_random(seed)
    return master_seed(rng)
