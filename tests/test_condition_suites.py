"""The v3 condition suites of the -v2 envs: what each case pins, the ``NAME:TAG``
selection, the generator reproducing the shipped files, and the per-condition report."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

import auv_gym
from auv_gym.conditions import CONDITIONS, condition_config, condition_processes, processes
from auv_gym.errors import ConfigError
from auv_gym.registry import SPECS
from auv_gym.suite import SUITES_DIR, load_suite, tags_of
from training import make_suite
from training.analysis import condition_suites

REALISTIC = [env_id for env_id, spec in SPECS.items() if spec.realistic]


def test_the_realistic_envs_are_the_v2_ids():
    assert REALISTIC == ["AUVDepth-v2", "ROVPositioning-v2"]


def _enabled(config: dict, path: str) -> bool:
    node = config
    for key in path.split("."):
        node = node[key]
    return node["enabled"]


@pytest.mark.parametrize("env_id", REALISTIC)
def test_every_process_is_on_by_default_and_each_condition_pins_all_of_them(env_id):
    default = auv_gym.default_config(env_id)
    assert all(_enabled(default, p) for p in processes(env_id))
    assert default["reward"]["kind"] == "tracking-v2"
    assert condition_processes(env_id, "nominal") == ()
    assert condition_processes(env_id, "all") == processes(env_id)
    for condition in CONDITIONS:
        env = gym.make(env_id, **condition_config(env_id, condition))
        on = {p for p in processes(env_id) if _enabled(env.unwrapped.config, p)}
        assert on == set(condition_processes(env_id, condition)), condition
    with pytest.raises(ConfigError) as err:
        condition_config(env_id, "storm")
    assert err.value.field == "condition"


@pytest.mark.parametrize("role", ["val", "test"])
@pytest.mark.parametrize("env_id", REALISTIC)
def test_the_shipped_suites_hold_every_condition_and_pin_every_process(env_id, role):
    suite = load_suite(SPECS[env_id].suites[role])
    assert suite.env_id == env_id and tags_of(suite) == list(CONDITIONS)
    sizes = {tag: len(load_suite(f"{suite.name}:{tag}").cases) for tag in CONDITIONS}
    assert len(set(sizes.values())) == 1 and sum(sizes.values()) == len(suite.cases)
    for case in suite.cases:
        (tag,) = case.tags
        for path in processes(env_id):
            assert _enabled(case.config, path) == (path in condition_processes(env_id, tag)), (case.id, path)


@pytest.mark.parametrize("env_id", REALISTIC)
def test_the_generator_reproduces_the_shipped_files(env_id):
    for name in (SPECS[env_id].suites["val"], f"{SPECS[env_id].suites['test']}-transient"):
        shipped = json.loads((SUITES_DIR / f"{name}.json").read_text())
        args = shipped["generator"].split()
        seed, n = int(args[args.index("--seed") + 1]), int(args[args.index("--cases") + 1])
        made = make_suite.make_condition_suite(name, seed, n, env_id, transient="--transient" in args)
        assert made == shipped, name


def test_a_tag_selects_its_cases_with_their_own_checksum():
    whole, sea = load_suite("depth-val-v3"), load_suite("depth-val-v3:sea")
    assert sea.name == "depth-val-v3:sea" and {c.tags for c in sea.cases} == {("sea",)}
    assert sea.checksum != whole.checksum and [c.id for c in sea.cases] == [c.id for c in whole.cases if "sea" in c.tags]
    with pytest.raises(ConfigError) as err:
        load_suite("depth-val-v3:storm")
    assert err.value.field == "tags" and "'sea'" in str(err.value)


@pytest.mark.parametrize("env_id", REALISTIC)
def test_the_report_has_a_table_per_condition_and_picks_the_strongest_on_validation(env_id, tmp_path):
    controllers = [c for c in SPECS[env_id].controllers if not c.endswith("-tuned")][:2]
    out = tmp_path / "report.md"
    assert condition_suites.main(["--env", env_id, "--controllers", ",".join(controllers), "--quick", "1",
                                  "--out", str(out)]) == 0
    result = json.loads(out.with_suffix(".json").read_text())
    assert list(result["conditions"]) == list(CONDITIONS) and result["strongest"] in controllers
    val = {r["controller"]: r for r in result["validation"]}
    within = [c for c in controllers if val[c]["attitude_violations"] == 0]
    expected = min(within or controllers, key=lambda c: val[c]["objective"])
    assert result["strongest"] == expected and result["strongest_qualified"] == bool(within)
    for rows in result["conditions"].values():
        assert {r["controller"] for r in rows} == set(controllers) and all(r["cases"] == 1 for r in rows)
    assert result["transient"]["rows"][0]["cases"] == 1
    text = out.read_text()
    assert all(f"## Test: {tag}" in text for tag in CONDITIONS) and "transient" in text


def test_the_report_reads_the_controllers_against_a_bound_of_the_test_suite(tmp_path):
    from training.analysis.condition_suites import first_per_tag

    test = first_per_tag(load_suite("depth-test-v3"), 1)
    # A made-up bound report on two of the six test cases: base J 2, bound J 1.
    rows = [{"seed": c.seed, "base": {"objective": 2.0}, "bound": {"objective": 1.0}} for c in test.cases[:2]]
    bound = tmp_path / "bound.json"
    bound.write_text(json.dumps({"suite": test.name, "checksum": test.checksum, "cases": rows}))
    out = tmp_path / "report.md"
    assert condition_suites.main(["--env", "AUVDepth-v2", "--controllers", "ct,ct-aftc-dzc", "--quick", "1",
                                  "--bound", str(bound), "--out", str(out)]) == 0
    result = json.loads(out.with_suffix(".json").read_text())
    b = result["against_bound"]["bound"]
    assert b["cases"] == 2 and b["headroom"] == 0.5 and set(b["controllers"]) == {"ct", "ct-aftc-dzc"}
    assert "## Test: against the bound" in out.read_text()
