"""Benchmark suites: versioned, explicit lists of test cases.

A case pins everything an episode depends on (plant multipliers, dead zone,
disturbance parameters, initial state, reference targets) as configuration
overrides with every randomization switched off, plus the seed of the remaining
stochastic process (disturbance noise). Every policy meets exactly the same case
(common random numbers). Suites ship in ``auv_gym/suites/`` and users may pass
their own JSON file of the same form::

    {"name": "...", "version": 1, "env_id": "AUVDepth-v0",
     "cases": [{"id": "c0", "scenario": "randomized", "seed": 7, "config": {...}}]}

``load_suite("depth-test-v3:sea")`` is the part of a suite whose cases carry the tag
``sea``: the condition suites of v3 are the tagged parts of one pinned file per role,
so the whole file is the pooled suite.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym

from auv_gym._config import merge_config, rename_keys
from auv_gym.errors import ConfigError, ConfigTypeError, UnknownConfigKeyError
from auv_gym.registry import SPECS

SUITES_DIR = Path(__file__).parent / "suites"
CASE_KEYS = {"id", "scenario", "seed", "config", "tags"}
SUITE_KEYS = {"name", "version", "env_id", "description", "cases", "checksum", "generator", "format_version"}
# The layout of a suite file. A file without the key is version 0, the same layout:
# every shipped suite, which so loads byte for byte as before.
SUITE_FORMAT_VERSION = 1


@dataclass(frozen=True)
class Case:
    """One test case: ``gymnasium.make(env_id, scenario=scenario, **config)`` reset with ``seed``."""

    id: str
    scenario: str
    seed: int
    config: dict[str, Any]
    tags: tuple[str, ...] = ()

    def make_env(self, env_id: str, **extra: Any) -> gym.Env:
        """The case's env; ``extra`` (e.g. ``base_controller``) is merged over the case config."""
        config, extra = _current_keys(env_id, self.config, warn=False), _current_keys(env_id, extra, warn=True)
        return gym.make(env_id, scenario=self.scenario, **merge_config(config, extra))


@dataclass(frozen=True)
class Suite:
    """A named, versioned list of cases for one env."""

    name: str
    version: int
    env_id: str
    cases: tuple[Case, ...]
    description: str = ""
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def checksum(self) -> str:
        return cases_checksum(self.raw.get("cases", []))


def cases_checksum(cases: list[dict[str, Any]]) -> str:
    """SHA-256 of the canonical JSON of the cases (key order and spacing do not matter)."""
    canonical = json.dumps(cases, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def load_suite(name_or_path: str | Path) -> Suite:
    """A shipped suite by name (``"depth-test-v1"``) or a JSON file of the documented form;
    ``NAME:TAG`` keeps only the cases tagged ``TAG`` (a ConfigError lists the tags)."""
    text = str(name_or_path)
    if ":" in Path(text).name:
        whole, tag = text.rsplit(":", 1)
        return select_tag(load_suite(whole), tag)
    path = Path(name_or_path)
    if not path.suffix:
        path = SUITES_DIR / f"{name_or_path}.json"
    if not path.exists():
        known = sorted(p.stem for p in SUITES_DIR.glob("*.json"))
        err = ConfigError(f"no suite {str(name_or_path)!r}; shipped suites: {known}, or pass a JSON file", field="cases")
        raise err
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        err = ConfigError(f"{path}: not valid JSON: {exc}", field="cases")
        raise err from None
    return parse_suite(data, source=str(path))


def parse_suite(data: Any, source: str = "<suite>") -> Suite:
    """Validate a suite mapping; errors name the offending key (e.g. ``cases[3].sed``)."""
    if not isinstance(data, dict):
        _type_error("<suite>", f"{source}: a suite is a JSON object")
    _check_keys(data, SUITE_KEYS, "", source)
    version = data.get("format_version", 0)
    if isinstance(version, bool) or not isinstance(version, int) or not 0 <= version <= SUITE_FORMAT_VERSION:
        err = ConfigError(
            f"{source}: suite format version {version!r}, this auv-gym reads versions 0 to {SUITE_FORMAT_VERSION}; "
            "load it with the release that wrote it, or upgrade auv-gym", field="format_version")
        raise err
    for key, kind in (("name", str), ("env_id", str), ("cases", list)):
        if not isinstance(data.get(key), kind):
            _type_error(key, f"{source}: `{key}` must be a {kind.__name__}")
    if "checksum" in data and data["checksum"] != cases_checksum(data["cases"]):
        err = ConfigError(f"{source}: the cases do not match the recorded checksum; the suite was edited", field="checksum")
        raise err
    cases = []
    seen: set[str] = set()
    for i, raw in enumerate(data["cases"]):
        where = f"cases[{i}]"
        if not isinstance(raw, dict):
            _type_error(where, f"{source}: {where} must be an object")
        _check_keys(raw, CASE_KEYS, where + ".", source)
        if not isinstance(raw.get("id"), str) or raw["id"] in seen:
            _type_error(f"{where}.id", f"{source}: {where}.id must be a unique string")
        seen.add(raw["id"])
        seed = raw.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
            _type_error(f"{where}.seed", f"{source}: {where}.seed must be an integer in [0, 2^63)")
        config = raw.get("config", {})
        if not isinstance(config, dict):
            _type_error(f"{where}.config", f"{source}: {where}.config must be an object")
        # A suite written before a key was renamed loads silently under the new name (the
        # checksum above covers the cases as written).
        config = _current_keys(data["env_id"], config, warn=False)
        cases.append(
            Case(raw["id"], str(raw.get("scenario", "randomized")), seed, config, tuple(raw.get("tags", ())))
        )
    return Suite(
        data["name"], int(data.get("version", 1)), data["env_id"], tuple(cases), data.get("description", ""), data
    )


def select_tag(suite: Suite, tag: str) -> Suite:
    """The cases of ``suite`` tagged ``tag``, as the suite ``{name}:{tag}``."""
    cases = tuple(c for c in suite.cases if tag in c.tags)
    if not cases:
        tags = sorted({t for c in suite.cases for t in c.tags})
        err = ConfigError(f"suite {suite.name!r} has no case tagged {tag!r}; its tags: {tags}", field="tags")
        raise err
    raw = {**suite.raw, "cases": [c for c in suite.raw.get("cases", []) if tag in c.get("tags", ())]}
    return dataclasses.replace(suite, name=f"{suite.name}:{tag}", cases=cases, raw=raw)


def tags_of(suite: Suite) -> list[str]:
    """The suite's tags in the order their first case appears."""
    return list(dict.fromkeys(t for c in suite.cases for t in c.tags))


def validate_cases(suite: Suite) -> None:
    """Build every case's env once, so a bad configuration key fails before any run."""
    for case in suite.cases:
        try:
            case.make_env(suite.env_id).close()
        except (ConfigError, ConfigTypeError) as exc:
            field_name = f"{case.id}.config.{exc.field}" if exc.field else case.id
            new = type(exc)(f"case {case.id!r}: {exc}", field=field_name)
            raise new from None


def _current_keys(env_id: str, config: dict[str, Any], warn: bool) -> dict[str, Any]:
    """``config`` with the keys ``env_id``'s core renamed under their names (an
    unregistered id: as it is; its env reports the id when made)."""
    spec = SPECS.get(env_id)
    return config if spec is None else rename_keys(config, spec.renamed_keys, warn=warn)


def _check_keys(data: dict[str, Any], allowed: set[str], prefix: str, source: str) -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        err = UnknownConfigKeyError(f"{source}: unknown key `{prefix}{unknown[0]}`; allowed: {sorted(allowed)}", field=prefix + unknown[0])
        raise err


def _type_error(field_name: str, message: str) -> None:
    err = ConfigTypeError(message, field=field_name)
    raise err
