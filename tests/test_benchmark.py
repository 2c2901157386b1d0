"""The fair benchmark (the -v1 envs): one set of actuator limits for every command
path, anti-windup in the adaptive laws, a reward whose return is minus the reported
objective, tuned presets that beat the paper gains on validation cases, the oracle
in the report, and the tuning command's smoke run."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import SPECS, tuned_presets
from auv_gym.suite import Suite, load_suite
from training.evaluation import compare
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.tuning import classical

V1 = [env_id for env_id in SPECS if env_id.endswith("-v1")]
AUV_LIMITS = np.array([100.0, 1000.0, 200.0])
ROV_LIMIT = 30.0


def contains(config: dict, part: dict) -> bool:
    """Whether every key of ``part`` has its value in ``config`` (nested dicts by key)."""
    return all(contains(config[k], v) if isinstance(v, dict) else config.get(k) == v for k, v in part.items())


def applied_bound(env_id: str, cfg: dict) -> tuple[str, np.ndarray]:
    """The info key of what the actuators applied and its bound under the limits: the
    AUV's generalized force is at most the limit (the dead zone only removes); an ROV
    thruster's thrust is at most its largest slope times the command limit."""
    if env_id.startswith("AUV"):
        return "tau_applied", np.asarray(cfg["saturation"]["limit"])
    dz = cfg["thrusters"]["dead_zone"]
    slope = max(max(dz["m_l"]), max(dz["m_r"])) * (1 + dz["slope_range"])
    return "thrust_applied", np.full(8, slope * cfg["thrusters"]["command_limit"])


def command_paths(env_id: str) -> list[tuple[str, dict, str]]:
    """(name, make kwargs, action pattern): every way a command reaches the plant."""
    spec = SPECS[env_id]
    strong = {"kp": 100.0, "kv": 40.0} if env_id.startswith("AUV") else {"lambda": [5.0] * 4, "eta": [5.0] * 4}
    paths = [(f"classical {c}", {"base_controller": c}, "zero") for c in spec.controllers]
    paths.append(("scratch +-1", {}, "bang"))
    for mode, (_, kwargs) in spec.residual_variants.items():
        base = {"base_controller": spec.controllers[0], "controller": strong, **kwargs}
        paths.append((f"residual +-1 on a saturating base ({mode})", base, "bang"))
    return paths


@pytest.mark.parametrize("env_id", V1)
def test_the_benchmark_limits_every_command_path(env_id):
    for name, kwargs, pattern in command_paths(env_id):
        env = gym.make(env_id, **kwargs)
        key, bound = applied_bound(env_id, env.unwrapped.config)
        rng = np.random.default_rng(0)
        peak, saturated = np.zeros_like(bound), False
        for episode in range(2):
            env.reset(seed=episode)
            for _ in range(120):
                shape = env.action_space.shape
                action = np.zeros(shape) if pattern == "zero" else rng.choice([-1.0, 1.0], size=shape)
                *_, terminated, truncated, info = env.step(action.astype(np.float32))
                applied = np.abs(info[key])
                assert np.all(applied <= bound * (1 + 1e-12)), f"{name}: {key} {applied} exceeds {bound}"
                peak = np.maximum(peak, applied)
                if terminated or truncated:
                    break
        saturated |= bool(np.any(peak >= 0.5 * bound))
        if pattern == "bang":
            assert saturated, f"{name}: the limits were never approached ({peak} vs {bound})"


@pytest.mark.parametrize("env_id", V1)
def test_full_actions_span_the_limits_and_paper_scenarios_stay_unlimited(env_id):
    cfg = auv_gym.default_config(env_id)
    if env_id.startswith("AUV"):
        assert cfg["saturation"] == {"enabled": True, "limit": AUV_LIMITS.tolist()}
        assert cfg["action"]["scale"] == cfg["residual"]["force_scale"] == AUV_LIMITS.tolist()
        assert auv_gym.default_config(env_id, "paper")["saturation"]["enabled"] is False
    else:
        t = cfg["thrusters"]
        assert t["saturate"] and t["command_limit"] == ROV_LIMIT == cfg["action"]["thruster_scale"]
        for case in ("case1", "case2"):
            assert auv_gym.default_config(env_id, case)["thrusters"]["saturate"] is False
    assert cfg["reward"]["kind"] == "tracking-v1"
    v0 = env_id.replace("-v1", "-v0")
    assert auv_gym.default_config(v0)["reward"]["kind"] == "shaped-v0", "v0 must stay reproducible"


def test_anti_windup_keeps_the_adaptive_laws_bounded_under_tight_limits():
    # Tight limits where, without anti-windup, the compensators wind up against the
    # saturation and half the episodes leave the envelope (measured: 7 of 16).
    suite = load_suite("depth-val-v2")
    tight = {"saturation": {"limit": [30.0, 200.0, 50.0]}}
    ended = {}
    for anti_windup in (False, True):
        policy = ClassicalPolicy("ct-aftc-dzc", **tight, controller={"anti_windup": anti_windup})
        rows = [case_metrics(run_case(policy, case, suite.env_id)) for case in suite.cases]
        ended[anti_windup] = sum(r["terminated"] for r in rows)
        assert all(np.isfinite(r["total_variation"]) for r in rows)
    assert ended[False] >= 5 and ended[True] <= 2, ended


def test_without_saturation_anti_windup_changes_nothing():
    env_a = gym.make("AUVDepth-v1", base_controller="ct-aftc-dzc", saturation={"enabled": False})
    env_b = gym.make("AUVDepth-v1", base_controller="ct-aftc-dzc", saturation={"enabled": False},
                     controller={"anti_windup": False})
    for env in (env_a, env_b):
        env.reset(seed=3)
    zero = np.zeros(3, np.float32)
    for _ in range(100):
        a, b = env_a.step(zero), env_b.step(zero)
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]


@pytest.mark.parametrize("suite_name", ["depth-val-v2", "rov-val-v2"])
def test_return_ranks_the_classical_controllers_like_the_objective(suite_name):
    suite = load_suite(suite_name)
    spec = SPECS[suite.env_id]
    cases = suite.cases[:8] if suite_name.startswith("rov") else suite.cases
    objective, ret = {}, {}
    for name in spec.controllers + (spec.oracle,) if spec.oracle else spec.controllers:
        rows = [case_metrics(run_case(ClassicalPolicy(name), case, suite.env_id)) for case in cases]
        assert not any(r["terminated"] for r in rows), name
        for r in rows:  # the return is minus the objective the report computes from the trace
            assert r["return"] == pytest.approx(-r["objective"], rel=1e-9, abs=1e-9)
        objective[name] = np.mean([r["objective"] for r in rows])
        ret[name] = np.mean([r["return"] for r in rows])
    assert sorted(ret, key=ret.get, reverse=True) == sorted(objective, key=objective.get)


@pytest.mark.parametrize("env_id", V1)
def test_tuned_presets_load_by_name_and_beat_the_paper_gains_on_validation(env_id):
    spec = SPECS[env_id]
    names = [n for n in tuned_presets(spec.core) if not spec.is_oracle(n)]
    assert names, f"no tuned presets for {env_id}: run python -m training.tune_classical --write"
    assert set(names) <= set(spec.controllers), "every tuned preset is a baseline of the env"
    presets = json.loads(auv_gym._core.tuned_presets())[spec.core]
    suite = load_suite(spec.suites["val"])
    for name in names:
        entry = presets[name]
        base = entry["base_controller"]
        assert name == f"{base}-tuned" and entry["provenance"]["suite"] == suite.name
        env = gym.make(env_id, base_controller=name)
        assert env.unwrapped.config["base_controller"] == base
        assert contains(env.unwrapped.config["controller"], entry["controller"])
        scores = {}
        for label in (base, name):
            rows = [case_metrics(run_case(ClassicalPolicy(label), c, suite.env_id)) for c in suite.cases]
            scores[label] = {m: np.mean([r[m] for r in rows])
                             for m in ("iae", "iae_yaw", "total_variation", "terminated", "success")}
        tuned, paper = scores[name], scores[base]
        assert tuned["iae"] + tuned["iae_yaw"] < paper["iae"] + paper["iae_yaw"], (name, tuned, paper)
        assert tuned["total_variation"] <= paper["total_variation"] * (1 + 1e-9), (name, tuned, paper)
        assert tuned["terminated"] <= paper["terminated"] and tuned["success"] >= paper["success"], name


def test_unknown_tuned_preset_names_the_field():
    with pytest.raises(ConfigError) as err:
        gym.make("AUVDepth-v1", base_controller="nope-tuned")
    assert err.value.field == "base_controller" and "tuned presets" in str(err.value)


def test_user_gains_override_a_tuned_preset():
    name = tuned_presets("Depth")[0]
    env = gym.make("AUVDepth-v1", base_controller=name, controller={"kv": 7.0})
    assert env.unwrapped.config["controller"]["kv"] == 7.0


def test_tuning_smoke_run_resumes_and_refuses_test_suites(tmp_path, capsys):
    storage = tmp_path / "ct.journal"
    presets = tmp_path / "tuned.json"
    args = ["--env", "AUVDepth-v1", "--controller", "ct", "--suite", "depth-val-v2", "--cases", "2",
            "--seed", "1", "--storage", str(storage), "--presets", str(presets)]
    classical.main([*args, "--trials", "3"])
    first = storage.read_text()
    classical.main([*args, "--trials", "4", "--write"])
    assert storage.read_text().startswith(first), "the study resumed instead of starting over"
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.load_study(study_name="depth-val-v2/ct", storage=JournalStorage(JournalFileBackend(str(storage))))
    assert len(study.trials) == 4
    out = capsys.readouterr().out
    if "no trial met" not in out:  # with 4 trials on 2 cases a feasible one is likely, not certain
        entry = json.loads(presets.read_text())["Depth"]["ct-tuned"]
        assert entry["provenance"]["trials"] == 4 and entry["provenance"]["suite"] == "depth-val-v2"
    with pytest.raises(SystemExit):
        classical.main(["--env", "AUVDepth-v1", "--controller", "ct", "--suite", "depth-test-v2", "--trials", "1"])


@pytest.mark.parametrize("suite_name, oracle", [("depth-val-v2", "oracle-tuned"), ("rov-val-v2", "oracle")])
def test_the_oracle_is_in_the_report_and_never_the_best_classical(tmp_path, suite_name, oracle):
    compare.main(["--suite", suite_name, "--limit", "2", "--out", str(tmp_path)])
    report = (tmp_path / "report.md").read_text()
    assert "(oracle: not a baseline)" in report
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["oracles"] == [oracle] and results["best_classical"] not in results["oracles"]


def test_the_report_reads_every_policy_against_a_bound_of_the_same_suite(tmp_path):
    suite = load_suite("depth-val-v2")
    cases = suite.cases[:3]
    j_ct = [case_metrics(run_case(ClassicalPolicy("ct"), c, suite.env_id))["objective"] for c in cases]
    # A made-up bound report: its base is ct per case, its bound half of that; the causal
    # oracle is given on two of the three cases only.
    rows = [{"seed": c.seed, "base": {"objective": j}, "bound": {"objective": j / 2},
             **({"causal": {"objective": 0.8 * j}} if k < 2 else {})} for k, (c, j) in enumerate(zip(cases, j_ct))]
    bound = tmp_path / "bound.json"
    bound.write_text(json.dumps({"suite": suite.name, "checksum": suite.checksum, "cases": rows}))
    out = tmp_path / "cmp"
    assert compare.main(["--suite", suite.name, "--limit", "3", "--policy", "ct", "--policy", "ct-aftc-dzc",
                         "--bound", str(bound), "--out", str(out)]) == 0
    result = json.loads((out / "results.json").read_text())["against_bound"]
    b = result["bound"]
    assert b["cases"] == 3 and b["headroom"] == pytest.approx(0.5)
    assert b["controllers"]["ct"]["share"] == pytest.approx(0.0, abs=1e-12) and b["controllers"]["ct"]["below"] == 0
    j_other = np.array([float(r["objective"]) for r in csv_rows(out, "ct-aftc-dzc")])
    assert b["controllers"]["ct-aftc-dzc"]["share"] == pytest.approx(
        (np.mean(j_ct) - j_other.mean()) / (np.mean(j_ct) / 2))
    assert result["causal"]["cases"] == 2 and result["causal"]["headroom"] == pytest.approx(0.2)
    report = (out / "report.md").read_text()
    assert "### Against the hindsight bound" in report and "### Against the causal oracle" in report
    assert (out / "j_vs_bound.png").stat().st_size > 10_000
    # A bound of another suite is refused, naming both.
    with pytest.raises(SystemExit, match="depth-val-v2"):
        compare.main(["--suite", "depth-test-v2", "--limit", "1", "--policy", "ct", "--bound", str(bound),
                      "--out", str(tmp_path / "other")])


def csv_rows(out, policy):
    import csv

    with (out / "per_case.csv").open() as fh:
        return [r for r in csv.DictReader(fh) if r["policy"] == policy]


def test_v2_suites_are_pinned():
    for name in ("depth-val-v2", "depth-test-v2", "rov-val-v2", "rov-test-v2"):
        suite = load_suite(name)
        assert isinstance(suite, Suite) and suite.version == 2 and suite.env_id.endswith("-v1")
        assert all(case.scenario == "benchmark" for case in suite.cases)
    assert set(load_suite("depth-val-v2").raw["cases"][0]) == {"id", "scenario", "seed", "config"}


@pytest.mark.parametrize("env_id", ["AUVDepth-v0", "AUVDepth-v1"])
def test_neutral_gain_schedule_is_the_base_controller_bit_for_bit(env_id):
    def states(mode: str, action: np.ndarray) -> list[np.ndarray]:
        env = gym.make(env_id, base_controller="ct-aftc-dzc", action_mode=mode)
        assert env.action_space.shape == action.shape
        env.reset(seed=2)
        return [env.step(action)[4]["state"].copy() for _ in range(80)]

    base = states("force", np.zeros(3, np.float32))
    assert all(np.array_equal(a, b) for a, b in zip(states("gains", np.zeros(6, np.float32)), base))
    faster = states("gains", np.full(6, 0.5, np.float32))
    assert not np.array_equal(faster[-1], base[-1])


def test_gain_range_is_validated():
    with pytest.raises(ConfigError) as err:
        gym.make("AUVDepth-v1", base_controller="ct", action_mode="gains", residual={"gain_range": 1.0})
    assert err.value.field == "residual.gain_range"


@pytest.mark.parametrize("suite_name", ["depth-val-v2", "rov-val-v2"])
def test_tracking_v2_pays_minus_the_objective_with_the_attitude(suite_name):
    # The same cases under tracking-v2: the return is still minus the objective the report
    # computes from the trace, which adds attitude_weight x the pitch's IAE (the AUV) and
    # nothing (the ROV, whose 4 DOF have no attitude beyond the yaw); success also asks
    # |pitch| <= attitude_limit throughout.
    import dataclasses

    suite = load_suite(suite_name)
    name = "ct-aftc-tuned" if suite_name.startswith("depth") else "afsmc-tuned"
    w = auv_gym.default_config(suite.env_id, "benchmark")["reward"]["tracking"]
    for case in suite.cases[:6]:
        v2 = dataclasses.replace(case, config={**case.config, "reward": {"kind": "tracking-v2"}})
        r1 = case_metrics(run_case(ClassicalPolicy(name), case, suite.env_id))
        r2 = case_metrics(run_case(ClassicalPolicy(name), v2, suite.env_id))
        assert r2["return"] == pytest.approx(-r2["objective"], rel=1e-9, abs=1e-9)
        assert r2["iae"] == r1["iae"] and r2["iae_attitude"] == r1["iae_attitude"]  # the same episode
        assert r2["objective"] == pytest.approx(r1["objective"] + w["attitude_weight"] * r1["iae_attitude"], rel=1e-12)
        assert r2["success"] == float(r1["success"] and r1["max_attitude"] <= w["attitude_limit"])
        if suite_name.startswith("rov"):
            assert r1["iae_attitude"] == 0.0 and r2["objective"] == r1["objective"]
        else:
            assert r1["iae_attitude"] > 0.0
    # The classical tuner's objective on the suite scored under tracking-v2 carries the attitude too.
    v2_suite = dataclasses.replace(suite, cases=tuple(
        dataclasses.replace(c, config={**c.config, "reward": {"kind": "tracking-v2"}}) for c in suite.cases))
    s1, s2 = (classical.suite_scores(s, name, {}, cases=2) for s in (suite, v2_suite))
    rows = [case_metrics(run_case(ClassicalPolicy(name), c, suite.env_id)) for c in suite.cases[:2]]
    assert s2["objective"] == pytest.approx(
        s1["objective"] + w["attitude_weight"] * np.mean([r["iae_attitude"] for r in rows]), rel=1e-12)
    _, info_v2 = gym.make(suite.env_id, reward={"kind": "tracking-v2"}).reset(seed=0)
    _, info_v1 = gym.make(suite.env_id).reset(seed=0)
    assert "reward_attitude" in info_v2 and "reward_attitude" not in info_v1


@pytest.mark.parametrize("env_id", [e for e, s in SPECS.items() if s.realistic])
def test_realistic_presets_reproduce_their_validation_scores_and_are_no_worse_than_the_paper_gains(env_id):
    spec = SPECS[env_id]
    names = tuned_presets(spec.core, realistic=True)
    assert names, f"no realistic presets for {env_id}: run python -m training.tune_classical --env {env_id} --write"
    assert set(names) <= set(spec.controllers)
    presets = json.loads(auv_gym._core.tuned_presets())[spec.core]
    suite = load_suite(spec.suites["val"])
    from training.tuning.classical import suite_scores

    for name in names:
        entry, provenance = presets[name], presets[name]["provenance"]
        assert name == f"{entry['base_controller']}{spec.preset_suffix}" and provenance["suite"] == suite.name
        assert provenance["suite_checksum"] == suite.checksum
        scores = suite_scores(suite, name, {})
        for key, value in provenance["scores"].items():  # bit for bit: the cases and the core are pinned
            assert scores[key] == pytest.approx(value, rel=1e-12, abs=1e-12), (name, key)
        paper = provenance["paper_gains"]
        assert scores["objective"] <= paper["objective"], name
        assert scores["total_variation"] <= paper["total_variation"] * (1 + 1e-9), name
        assert scores["terminated"] <= paper["terminated"] and scores["success"] >= paper["success"], name
        assert scores["attitude_violation"] <= paper["attitude_violation"], name


def test_a_terminated_episode_is_charged_in_j_as_the_reward_charges_it():
    # Computed torque at the paper gains loses every `all` case of the v3 suite (pitch).
    suite = load_suite("depth-val-v3:all")
    rows = [case_metrics(run_case(ClassicalPolicy("ct"), c, suite.env_id)) for c in suite.cases[:3]]
    assert all(r["terminated"] for r in rows)
    for r in rows:
        assert r["objective"] == pytest.approx(-r["return"], rel=1e-9)
        assert r["objective"] > r["iae"] + 10.0 * 1.0  # at least a second charged at the 10 m bound
