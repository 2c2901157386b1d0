"""The one table of auv-gym's environments. Everything per env is derived from it:
Gymnasium registration, ``default_config``, the vector and SB3 classes, the
controller lists, and the evaluation hooks (what is tracked and how its error is
measured), so adding an env is its class file plus one :class:`EnvSpec` here.
"""

from __future__ import annotations

from collections.abc import Callable
import json
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

from auv_gym import _core


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


@dataclass(frozen=True)
class Tracking:
    """What one agent step tracked: the value, its reference, the error the benchmark
    integrates (IAE), a secondary angle error (0 where there is none) and the attitude
    the tracking-v2 objective charges and bounds (the AUV's pitch; 0 where none)."""

    value: float
    reference: float
    error: float
    angle_error: float = 0.0
    attitude: float = 0.0


def depth_tracking(info: dict[str, Any]) -> Tracking:
    return Tracking(info["depth"], info["depth_ref"], info["depth_ref"] - info["depth"], attitude=info["pitch"])


def pose_tracking(info: dict[str, Any]) -> Tracking:
    """The 3-D position error norm, with the yaw error as the angle."""
    pose, ref = info["pose"], info["pose_ref"]
    return Tracking(
        float(np.linalg.norm(pose[:3])),
        float(np.linalg.norm(ref[:3])),
        float(np.linalg.norm(ref[:3] - pose[:3])),
        _wrap(ref[3] - pose[3]),
    )


def pitch_tracking(info: dict[str, Any]) -> Tracking:
    return Tracking(info["pitch"], info["pitch_ref"], info["pitch_ref"] - info["pitch"])


class ResidualVariant(NamedTuple):
    """One way an agent acts on a base controller: its action length and the
    ``make`` keywords (besides ``base_controller``) that select it (an ``action_mode``)."""

    length: int
    kwargs: dict[str, Any]


@dataclass(frozen=True)
class EnvSpec:
    """One registered env.

    ``stem`` names its classes: ``{stem}Env`` in ``auv_gym.envs.{module}``,
    ``{stem}VectorEnv`` in ``auv_gym.vector`` and ``{stem}SB3VecEnv`` in
    ``auv_gym.sb3``; ``core`` names the native classes ``_core.{core}Env`` and
    ``_core.{core}Batch``.
    """

    id: str
    stem: str
    module: str
    core: str
    controllers: tuple[str, ...]
    tracking: Callable[[dict[str, Any]], Tracking]
    tracked: str
    """What ``Tracking.value`` is, with its unit, for tables and plots."""
    error_name: str
    """What the benchmark's IAE integrates, in words."""
    error_label: str
    """What ``Tracking.error`` is, in mm, for plots."""
    signed_error: bool
    """Whether the error has a sign (a norm does not)."""
    down_positive: bool = False
    """Whether the tracked value grows downwards (depth), so plots invert its axis."""
    residual_variants: dict[str, ResidualVariant] = field(default_factory=dict)
    """The residual modes by name (``training.train --residual-mode``); the first is
    the default."""
    suites: dict[str, str] = field(default_factory=dict)
    """Benchmark suites by role (``"val"``, ``"test"``)."""
    default_scenario: str = "randomized"
    """The scenario ``make`` uses unless told otherwise."""
    rust_id: str = ""
    """The core's name of the task (``default_config``); the id itself when empty."""
    oracle: str | None = None
    """The env's oracle controller (not a baseline: it knows the true plant), if any."""
    tv_key: str = "command_tv"
    """The info key whose sum is the benchmark's total variation."""
    effort_key: str = "tau_command"
    """The info key whose squared norm, integrated, is the benchmark's effort."""
    preset_suffix: str = "-tuned"
    """What ``training.tune_classical --write`` appends to a controller's name for the
    preset tuned on this env's validation suite."""
    predictive: tuple[str, ...] = ()
    """The MPC bases (``base_controller="mpc"`` and its tuned preset): causal baselines
    that plan every step, seconds per episode, so they are compared on request
    (``training.mpc_base``, ``training.compare --policy``) rather than among
    ``controllers`` in every sweep."""

    def is_oracle(self, name: str) -> bool:
        """Whether ``name`` is this env's oracle (its tuned preset included)."""
        return self.oracle is not None and name in (self.oracle, f"{self.oracle}-tuned")

    @property
    def oracle_preset(self) -> str | None:
        """The oracle a comparison shows: its tuned preset where one exists (gains tuned
        like the baselines'), else the oracle itself."""
        if self.oracle is None:
            return None
        tuned = f"{self.oracle}-tuned"
        return tuned if tuned in tuned_presets(self.core) else self.oracle

    def residual(self, mode: str) -> ResidualVariant:
        """The residual variant ``mode``; a ConfigError names the env's modes."""
        try:
            return self.residual_variants[mode]
        except KeyError:
            from auv_gym.errors import ConfigError

            raise ConfigError(
                f"{self.id} has no residual mode {mode!r}; modes: {list(self.residual_variants)}", field="residual_mode"
            ) from None

    @property
    def realistic(self) -> bool:
        """Whether the env's default scenario switches every realistic process on (-v2)."""
        return self.default_scenario == "realistic"

    @property
    def core_id(self) -> str:
        return self.rust_id or self.id

    @property
    def renamed_keys(self) -> list[tuple[str, str]]:
        """The configuration keys the core renamed, as (former name, name): the former
        names still work (``make`` warns that they are deprecated)."""
        return list(getattr(_core, f"{self.core}Env").renamed_keys)

    @property
    def entry_point(self) -> str:
        return f"auv_gym.envs.{self.module}:{self.stem}Env"

    @property
    def vector_entry_point(self) -> str:
        return f"auv_gym.vector:{self.stem}VectorEnv"


PAPER_A_CONTROLLERS = ("ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc")
"""Paper A's Examples 1-4, in order."""

PAPER_B_CONTROLLERS = ("smc", "afsmc")
PID = "pid"
"""Not the papers': a PID per DOF with a filtered derivative and anti-windup (the -v2
envs list it; ``base_controller="pid"`` works on every version of the task)."""
"""Paper B's boundary-layer sliding-mode controller and its adaptive fuzzy version."""

REALISTIC_SUFFIX = "-realistic-tuned"
"""The presets tuned under the realistic conditions (the -v2 envs, on their pooled v3
validation suite)."""


def _preset_names(core: str, realistic: bool) -> list[str]:
    """The names of the presets compiled into the core for task family ``core`` (the
    classical ones and the MPC's), tuned on the v2 suites or, with ``realistic``, under
    the realistic conditions; sorted."""
    names = sorted(json.loads(_core.tuned_presets()).get(core, {}))
    return [n for n in names if n.endswith(REALISTIC_SUFFIX) == realistic]


def tuned_presets(core: str, realistic: bool = False) -> tuple[str, ...]:
    """The tuned classical controller presets of task family ``core``: those tuned on
    the v2 suites (for the -v1 envs), or with ``realistic`` those tuned under the
    realistic conditions."""
    return tuple(n for n in _preset_names(core, realistic) if not n.startswith(MPC))


MPC = "mpc"
"""``base_controller="mpc"``: the model-predictive controller over the paper's full
controller; its tuned presets are ``mpc<preset_suffix>`` (``EnvSpec.predictive``)."""


def mpc_presets(core: str, realistic: bool = False) -> tuple[str, ...]:
    """``"mpc"`` and the family's tuned MPC presets (those of the -v2 envs with ``realistic``)."""
    return (MPC, *(n for n in _preset_names(core, realistic) if n.startswith(MPC)))


_AUV_V0 = EnvSpec(
    "AUVDepth-v0", "AUVDepth", "depth", "Depth", PAPER_A_CONTROLLERS, depth_tracking, "depth [m]", "depth-tracking",
    "$z_d - z$ [mm]", signed_error=True, down_positive=True,
    residual_variants={
        "force": ResidualVariant(3, {}),
        "reference": ResidualVariant(1, {"action_mode": "reference"}),
        "gains": ResidualVariant(6, {"action_mode": "gains"}),
    },
    suites={"val": "depth-val-v1", "test": "depth-test-v1"},
    predictive=mpc_presets("Depth"),
)
_ROV_V0 = EnvSpec(
    "ROVPositioning-v0", "ROVPositioning", "rov", "Rov", PAPER_B_CONTROLLERS, pose_tracking,
    "distance from the origin [m]", "position-tracking (error norm)", "position error norm [mm]", signed_error=False,
    residual_variants={
        "force": ResidualVariant(4, {}),
        "thrusters": ResidualVariant(8, {"action_mode": "thrusters"}),
        "gains": ResidualVariant(8, {"action_mode": "gains"}),
    },
    suites={"test": "rov-test-v1"},
    predictive=mpc_presets("Rov"),
)
# v1: the fair benchmark. The same task in its "benchmark" scenario: one set of actuator
# limits for every command, the tracking-v1 reward, tuned presets among the baselines,
# and TV and effort measured on the applied force.
_V1 = {"default_scenario": "benchmark", "tv_key": "applied_tv", "effort_key": "tau_applied"}

SPECS: dict[str, EnvSpec] = {
    spec.id: spec
    for spec in (
        _AUV_V0,
        _ROV_V0,
        EnvSpec("AUVPitch-v0", "AUVPitch", "pitch", "Pitch", (), pitch_tracking, "pitch [rad]", "pitch-tracking",
                "$\\theta_d - \\theta$ [mrad]", signed_error=True),
        replace(_AUV_V0, id="AUVDepth-v1", rust_id=_AUV_V0.id, oracle="oracle",
                controllers=PAPER_A_CONTROLLERS + tuple(n for n in tuned_presets("Depth") if not n.startswith("oracle")),
                suites={"val": "depth-val-v2", "test": "depth-test-v2"}, **_V1),
        replace(_ROV_V0, id="ROVPositioning-v1", rust_id=_ROV_V0.id, oracle="oracle",
                controllers=PAPER_B_CONTROLLERS + tuned_presets("Rov"),
                suites={"val": "rov-val-v2", "test": "rov-test-v2"}, **{**_V1, "effort_key": "thrust_applied"}),
    )
}
# v2: realistic conditions. The v1 benchmark with every process on (actuator lag, sensing,
# events, the sea), the tracking-v2 objective and small initial offsets; scored on the v3
# condition suites (one file per role, a tag per condition, the transient apart).
_V2 = {"default_scenario": "realistic", "preset_suffix": REALISTIC_SUFFIX}
SPECS |= {
    spec.id: spec
    for spec in (
        replace(SPECS["AUVDepth-v1"], id="AUVDepth-v2", suites={"val": "depth-val-v3", "test": "depth-test-v3"},
                controllers=(*SPECS["AUVDepth-v1"].controllers, PID, *tuned_presets("Depth", realistic=True)),
                predictive=mpc_presets("Depth", realistic=True), **_V2),
        replace(SPECS["ROVPositioning-v1"], id="ROVPositioning-v2", suites={"val": "rov-val-v3", "test": "rov-test-v3"},
                controllers=(*SPECS["ROVPositioning-v1"].controllers, PID, *tuned_presets("Rov", realistic=True)),
                predictive=mpc_presets("Rov", realistic=True), **_V2),
    )
}

ENV_IDS = tuple(SPECS)


def spec(env_id: str) -> EnvSpec:
    """The spec of ``env_id``, or a ConfigError naming the known ids."""
    try:
        return SPECS[env_id]
    except KeyError:
        from auv_gym.errors import ConfigError

        raise ConfigError(f"unknown env id {env_id!r}; auv-gym registers {list(SPECS)}", field="env_id") from None


def env_of_controller(name: str) -> EnvSpec | None:
    """The first registered env whose base controller (MPC or oracle included) ``name`` is."""
    return next((s for s in SPECS.values() if name in s.controllers + s.predictive or s.is_oracle(name)), None)


def stems() -> dict[str, EnvSpec]:
    """One spec per class stem (the first registered): versions of a task share classes."""
    out: dict[str, EnvSpec] = {}
    for s in SPECS.values():
        out.setdefault(s.stem, s)
    return out
