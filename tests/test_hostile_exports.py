"""Hostile policy exports through the binding: a truncated or bit-flipped weights
file, a huge header size, NaN weights, a wrong dtype, an oversized manifest and
layers that do not chain each raise ``ConfigError`` naming the file, never a panic.
The long fuzz is ``rust/auv-core/tests/export_fuzz.rs``."""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from auv_gym import _core
from auv_gym.errors import ConfigError

FIXTURE = Path(__file__).resolve().parents[1] / "rust/auv-core/tests/fixtures/ppo-residual-s0"


@pytest.fixture
def export(tmp_path):
    dest = tmp_path / "export"
    dest.mkdir()
    for name in ("policy.json", "policy.safetensors"):
        shutil.copy(FIXTURE / name, dest / name)
    return dest


def _split(raw: bytes):
    (n,) = struct.unpack("<Q", raw[:8])
    return json.loads(raw[8 : 8 + n]), raw[8 + n :]


def _join(header, data: bytes) -> bytes:
    h = json.dumps(header).encode()
    return struct.pack("<Q", len(h)) + h + data


def _weights_edits():
    def truncated(raw):
        return raw[: len(raw) // 2]

    def huge_header(raw):
        return struct.pack("<Q", 2**63) + raw[8:]

    def nan_weight(raw):
        # In a tensor the policy uses (tensors the manifest does not name are not read).
        header, data = _split(raw)
        used = json.loads((FIXTURE / "policy.json").read_text())["layers"][0]["weight"]
        start = header[used]["data_offsets"][0] + 4 * 7
        return _join(header, data[:start] + struct.pack("<f", float("nan")) + data[start + 4 :])

    def wrong_dtype(raw):
        header, data = _split(raw)
        name = next(k for k in header if k != "__metadata__")
        header[name]["dtype"] = "I32"
        return _join(header, data)

    def wrong_shape(raw):
        header, data = _split(raw)
        name = next(k for k in header if k != "__metadata__")
        header[name]["shape"] = [3, 10**9]
        return _join(header, data)

    return [truncated, huge_header, nan_weight, wrong_dtype, wrong_shape]


@pytest.mark.parametrize("edit", _weights_edits(), ids=lambda f: f.__name__)
def test_a_hostile_weights_file_is_a_config_error_naming_it(export, edit):
    weights = export / "policy.safetensors"
    weights.write_bytes(edit(weights.read_bytes()))
    with pytest.raises(ConfigError, match="policy.safetensors") as err:
        _core.Policy(str(export))
    assert err.value.field


def test_layers_that_do_not_chain_are_named(export):
    manifest = json.loads((export / "policy.json").read_text())
    manifest["layers"][1]["in_features"] += 1
    (export / "policy.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="policy.json") as err:
        _core.Policy(str(export))
    assert err.value.field == "layers[1].in_features"


def test_an_oversized_manifest_is_refused_unread(export):
    with open(export / "policy.json", "r+b") as f:
        f.truncate(64 << 20)  # sparse: refused by its size
    with pytest.raises(ConfigError, match="MiB"):
        _core.Policy(str(export))


def test_the_untouched_fixture_acts(export):
    policy = _core.Policy(str(export))
    action = policy.act(np.zeros(policy.observation_dim, np.float32))
    assert np.isfinite(action).all()
