"""The search spaces, as define-by-run functions of an Optuna trial (the serial and the
Ray tuner call the same ones, so both search the same space under the same names):
an agent's hyperparameters (:func:`ppo_space`, :func:`off_policy_space`), the
problem's levers (:func:`env_space`) and a classical controller's gains (:data:`SPACES`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from auv_gym import registry
from training.agents.algorithms import OFF_POLICY, RECURRENT


def ppo_space(trial: Any) -> dict[str, Any]:
    n_steps = trial.suggest_categorical("n_steps", [128, 256, 512])
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 1e-3, log=True),
        "n_steps": n_steps,
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99, 0.995]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True),
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": trial.suggest_float("log_std_init", -4.0, -0.5)},
    }


def recurrent_space(trial: Any) -> dict[str, Any]:
    """PPO's space with the LSTM's width (RecurrentPPO)."""
    out = ppo_space(trial)
    out["policy_kwargs"]["lstm_hidden_size"] = trial.suggest_categorical("lstm_hidden_size", [32, 64, 128])
    return out


def off_policy_space(trial: Any) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_float("learning_rate", 3e-5, 1e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "learning_starts": trial.suggest_categorical("learning_starts", [2000, 10000, 20000]),
        "warmup_noise": trial.suggest_float("warmup_noise", 0.02, 0.5, log=True),
        "residual_log_std": trial.suggest_float("residual_log_std", -4.0, -1.0),
    }


def env_space(trial: Any, env_id: str, mode: str) -> dict[str, Any]:
    """The residual's authority and the reward weights: levers of the problem, not
    the learner, searched like hyperparameters (the score stays the benchmark's)."""
    out: dict[str, Any] = {
        "reward": {"tracking": {
            "tv_weight": trial.suggest_float("tv_weight", 1e-6, 1e-3, log=True),
            "effort_weight": trial.suggest_float("effort_weight", 1e-3, 0.3, log=True),
        }},
    }
    if mode == "gains":
        out["residual"] = {"gain_range": trial.suggest_categorical("gain_range", [2.0, 4.0, 8.0])}
    elif mode == "force":
        fraction = trial.suggest_float("force_fraction", 0.05, 1.0, log=True)
        out["residual"] = {"force_scale": _force_scale(env_id, fraction)}
    return out


def _force_scale(env_id: str, fraction: float) -> list[float]:
    import gymnasium as gym

    env = gym.make(env_id)
    full = env.unwrapped.config["residual"]["force_scale"]
    env.close()
    return [fraction * f for f in full]


def agent_space(algo: str) -> Callable[[Any], dict[str, Any]]:
    """The hyperparameter space of ``algo``: :func:`off_policy_space` for SAC and TQC,
    :func:`recurrent_space` for RecurrentPPO, else PPO's."""
    if algo in OFF_POLICY:
        return off_policy_space
    return recurrent_space if algo in RECURRENT else ppo_space


Space = Callable[[Any], dict[str, Any]]
"""Maps an Optuna trial to the ``controller`` overrides it proposes."""


def _per_dof(trial: Any, name: str, low: float, high: float, dofs: tuple[str, ...]) -> list[float]:
    return [trial.suggest_float(f"{name}_{d}", low, high, log=True) for d in dofs]


def paper_a_space(controller: str) -> Space:
    """Per-DOF kp and kv for every Paper A controller; the compensators' adaptation
    gains where they are present, and for the trajectory compensator q2, which sets
    the rate its adaptation pins the depth error to (see the README's reading)."""

    def space(trial: Any) -> dict[str, Any]:
        dofs = ("surge", "heave", "pitch")
        out: dict[str, Any] = {"kp": _per_dof(trial, "kp", 1.0, 100.0, dofs), "kv": _per_dof(trial, "kv", 1.0, 40.0, dofs)}
        if "aftc" in controller:
            out["trajectory"] = {"gamma": trial.suggest_float("aftc_gamma", 0.1, 100.0, log=True)}
            out["q"] = [500.0, trial.suggest_float("q2", 1.0, 1e5, log=True)]
        if "dzc" in controller:
            out["dead_zone"] = {
                "gamma": trial.suggest_float("dzc_gamma", 1.0, 2000.0, log=True),
                "kappa": trial.suggest_float("dzc_kappa", 0.0, 1.0),
            }
        return out

    return space


def paper_b_space(controller: str) -> Space:
    """lambda, eta and phi of SMC/AFSMC, one value for the three translations and one for yaw."""

    def space(trial: Any) -> dict[str, Any]:
        def pair(name: str, low: float, high: float) -> list[float]:
            xyz = trial.suggest_float(f"{name}_xyz", low, high, log=True)
            yaw = trial.suggest_float(f"{name}_yaw", low, high, log=True)
            return [xyz, xyz, xyz, yaw]

        return {"lambda": pair("lambda", 0.1, 10.0), "eta": pair("eta", 0.01, 10.0), "phi": pair("phi", 0.005, 1.0)}

    return space


def _pid_auv(trial: Any) -> dict[str, Any]:
    dofs = ("surge", "heave", "pitch")
    return {"kp": _per_dof(trial, "kp", 0.1, 100.0, dofs), "kv": _per_dof(trial, "kv", 0.1, 40.0, dofs),
            "pid": {"ki": _per_dof(trial, "ki", 0.01, 50.0, dofs),
                    "derivative_filter": trial.suggest_float("derivative_filter", 0.01, 1.0, log=True)}}


def _pid_rov(trial: Any) -> dict[str, Any]:
    def pair(name: str, low: float, high: float) -> list[float]:
        xyz = trial.suggest_float(f"{name}_xyz", low, high, log=True)
        yaw = trial.suggest_float(f"{name}_yaw", low, high, log=True)
        return [xyz, xyz, xyz, yaw]

    return {"pid": {"kp": pair("kp", 0.05, 20.0), "ki": pair("ki", 0.001, 5.0), "kv": pair("kv", 0.1, 20.0),
                    "derivative_filter": trial.suggest_float("derivative_filter", 0.01, 1.0, log=True)}}


def space_of(controller: str, env_id: str) -> Space:
    """The search space of ``controller``'s gains on ``env_id``. The PID's depends on the
    vehicle: the AUV's kp, kv (1/s^2, 1/s) and ``pid.ki`` (1/s^3) per [surge, heave,
    pitch]; the ROV's ``pid`` section, one value for the three translations and one for
    yaw (as the sliding-mode spaces); both with the derivative filter."""
    if controller == registry.PID:
        return _pid_rov if registry.spec(env_id).core == "Rov" else _pid_auv
    return SPACES[controller](controller)


SPACES: dict[str, Callable[[str], Space]] = {
    **{name: paper_a_space for name in (*registry.PAPER_A_CONTROLLERS, "oracle")},
    **{name: paper_b_space for name in registry.PAPER_B_CONTROLLERS},
}
