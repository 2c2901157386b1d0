"""The realistic processes an env can switch on, and the v3 conditions that group them.

A process is a config section with an ``enabled`` flag: ``actuator_dynamics``,
``sensing``, each event (``events.payload``, ``events.thruster_fault``) and each part of
the sea (``sea.waves``, ``sea.current``). A condition names the processes it switches on
(:data:`CONDITIONS`); :func:`condition_config` gives the ``gym.make`` keywords that switch
on exactly those and pin every other one off, so it means the same under the -v1 envs
(everything off by default) and the -v2 envs (everything on by default). The v3 suites
(``training.make_suite``) are written with it.
"""

from __future__ import annotations

from typing import Any

import auv_gym
from auv_gym.errors import ConfigError

CONDITIONS: dict[str, tuple[str, ...]] = {
    "nominal": (),
    "sensing": ("sensing",),
    "actuation": ("actuator_dynamics",),
    "sea": ("sea.",),
    "events": ("events.",),
    "all": ("",),
}
"""Each v3 condition as prefixes of the processes it switches on (``""``: every one)."""


def processes(env_id: str) -> tuple[str, ...]:
    """The dotted paths of ``env_id``'s processes, in config order."""
    cfg = auv_gym.default_config(env_id)
    out = [key for key in ("actuator_dynamics", "sensing") if isinstance(cfg.get(key), dict)]
    for group in ("events", "sea"):
        out += [f"{group}.{name}" for name, part in cfg.get(group, {}).items()
                if isinstance(part, dict) and "enabled" in part]
    return tuple(out)


def condition_processes(env_id: str, condition: str) -> tuple[str, ...]:
    """The processes ``condition`` switches on; a ConfigError lists the conditions."""
    try:
        prefixes = CONDITIONS[condition]
    except KeyError:
        raise ConfigError(f"no condition {condition!r}; conditions: {list(CONDITIONS)}", field="condition") from None
    return tuple(p for p in processes(env_id) if any(p.startswith(x) for x in prefixes))


def pinned(env_id: str, on: tuple[str, ...] | set[str]) -> dict[str, Any]:
    """``gym.make`` keywords setting every process's ``enabled`` flag: true for ``on``."""
    unknown = set(on) - set(processes(env_id))
    if unknown:
        raise ConfigError(f"{env_id} has no process {sorted(unknown)[0]!r}; processes: {list(processes(env_id))}",
                          field="condition")
    config: dict[str, Any] = {}
    for path in processes(env_id):
        node = config
        for key in path.split("."):
            node = node.setdefault(key, {})
        node["enabled"] = path in on
    return config


def condition_config(env_id: str, condition: str) -> dict[str, Any]:
    """The ``gym.make`` keywords of ``condition``: its processes on, every other one off."""
    return pinned(env_id, condition_processes(env_id, condition))
