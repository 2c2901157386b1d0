"""Rendering: rgb_array frames of every env, human-mode errors, RecordVideo and the video commands."""

from __future__ import annotations

import pickle
import sys

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.registry import SPECS
from auv_gym.errors import ConfigError

pytest.importorskip("matplotlib")

# A base controller where the env has one, so the vehicle moves under a zero action.
BASE = {env_id: {"base_controller": spec.controllers[-1]} if spec.controllers else {} for env_id, spec in SPECS.items()}
SCENARIO = {"AUVDepth-v0": "paper", "ROVPositioning-v0": "case1"}


@pytest.fixture(params=auv_gym.ENV_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return request.param


def make(env_id: str, **kwargs):
    return gym.make(env_id, render_mode="rgb_array", **kwargs)


def assert_frame(frame: np.ndarray) -> None:
    assert isinstance(frame, np.ndarray) and frame.shape == (480, 640, 3)
    assert frame.dtype == np.uint8 and frame.flags.c_contiguous


def test_frame_is_an_rgb_uint8_array_and_rendering_is_idempotent(env_id):
    env = make(env_id)
    env.reset(seed=0)
    frame = env.render()
    assert_frame(frame)
    assert 20 < frame.mean() < 250  # neither blank nor black
    np.testing.assert_array_equal(frame, env.render())
    env.close()


def test_frame_before_any_reset_is_valid(env_id):
    env = make(env_id)
    assert_frame(env.unwrapped.render())
    env.close()


def test_frames_change_as_the_vehicle_moves(env_id):
    env = make(env_id, scenario=SCENARIO.get(env_id, SPECS[env_id].default_scenario), **BASE[env_id])
    env.reset(seed=0)
    first = env.render()
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(40):
        env.step(zero)
    later = env.render()
    assert_frame(later)
    changed = (first != later).any(axis=2).sum()
    assert changed > 2000, changed  # more than the clock: the vehicle, its path, the forces
    env.close()


def test_step_and_reset_keep_working_after_an_episode(env_id):
    env = make(env_id, episode_time=0.5)
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
        assert_frame(env.render())
    env.close()


def test_a_rendering_env_pickles_without_its_renderer(env_id):
    env = make(env_id)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    assert copy.render_mode == "rgb_array" and copy._frames is not env.unwrapped._frames
    assert_frame(copy.render())
    env.close()


def test_an_invalid_render_mode_names_the_field(env_id):
    cls = gym.spec(env_id).entry_point
    module, name = cls.split(":")
    env_class = getattr(__import__(module, fromlist=[name]), name)
    with pytest.raises(ConfigError) as err:
        env_class(render_mode="ansi")
    assert err.value.field == "render_mode"


@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes:UserWarning")
def test_an_invalid_render_mode_through_make(env_id):
    with pytest.raises(ConfigError) as err:
        gym.make(env_id, render_mode="video")
    assert err.value.field == "render_mode"


def _runs_headless_in_human_mode(env_id: str, match: str) -> None:
    """The env warns, runs, and its render() returns None (no window)."""
    with pytest.warns(UserWarning, match=match):
        env = gym.make(env_id, render_mode="human")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render() is None
    env.close()


@pytest.mark.skipif(sys.platform in ("darwin", "win32"), reason="these platforms always have a display")
def test_human_mode_without_a_display_warns_and_shows_no_window(env_id, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    _runs_headless_in_human_mode(env_id, "DISPLAY is not set")


def test_human_mode_without_an_interactive_backend_warns_and_shows_no_window(env_id, monkeypatch):
    import matplotlib

    matplotlib.use("agg")
    monkeypatch.setenv("DISPLAY", ":0")
    _runs_headless_in_human_mode(env_id, "not interactive")


@pytest.mark.skipif(sys.platform in ("darwin", "win32"), reason="these platforms always have a display")
@pytest.mark.filterwarnings("ignore:render_mode='human' shows no window:UserWarning")
def test_gymnasium_check_env_with_its_render_check_passes_headless(env_id, monkeypatch):
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id)
    check_env(env.unwrapped)  # makes the env in each declared render mode, "human" included
    env.close()


@pytest.fixture
def video_libs() -> None:
    """imageio and its ffmpeg binary (the ``render`` extra), needed to write and read videos."""
    pytest.importorskip("imageio")
    pytest.importorskip("imageio_ffmpeg")


def read_video(path) -> tuple[int, np.ndarray]:
    """Frame count and first frame. (Reading every frame would let ffmpeg exit first, and
    imageio-ffmpeg then leaves its pipes open: a ResourceWarning.)"""
    import imageio.v2 as imageio

    with imageio.get_reader(path) as reader:
        return reader.count_frames(), reader.get_data(0)


def test_record_video_writes_an_mp4(env_id, tmp_path, video_libs):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    folder = tmp_path / "videos"  # RecordVideo warns about an existing folder
    env = RecordVideo(make(env_id, episode_time=1.0), video_folder=str(folder),
                      episode_trigger=lambda _: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        done = terminated or truncated
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 0
    count, frame = read_video(videos[0])
    assert count == 21 and frame.shape == (480, 640, 3)  # reset + 20 steps


@pytest.mark.parametrize(("env_id", "case", "policy"), [
    ("AUVDepth-v0", "paper-a", "ct-aftc-dzc"),
    ("ROVPositioning-v0", "paper-b-case1", "afsmc"),
])
def test_training_video_writes_a_classical_controller_on_a_case(env_id, case, policy, tmp_path, video_libs):
    from training.evaluation.video import main

    out = tmp_path / "video.mp4"
    args = ["--env", env_id, "--case", case, "--policy", policy, "--duration", "0.5", "--out", str(out)]
    assert main(args) == 0
    count, frame = read_video(out)
    assert count == 11 and frame.shape == (480, 640, 3)


def test_training_video_plays_a_pretrained_ppo_run(tmp_path, video_libs):
    pytest.importorskip("stable_baselines3")
    from pathlib import Path

    from training.evaluation.video import main

    run = Path(__file__).parents[1] / "training" / "pretrained" / "residual-s0"
    out = tmp_path / "ppo.mp4"
    assert main(["--suite", "depth-test-v1", "--case", "depth-test-v1-000", "--policy", str(run),
                 "--duration", "0.25", "--out", str(out)]) == 0
    assert read_video(out)[0] == 6


def test_training_video_rejects_an_unknown_case_or_policy(tmp_path, capsys):
    from training.evaluation.video import main

    with pytest.raises(SystemExit):
        main(["--case", "no-such-case", "--policy", "ct", "--out", str(tmp_path / "x.mp4")])
    assert "no case 'no-such-case'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--policy", "lqr", "--out", str(tmp_path / "x.mp4")])
    assert "unknown controller 'lqr'" in capsys.readouterr().err


def test_paper_a_video(tmp_path, video_libs):
    from auv_gym.papers.__main__ import main

    assert main(["a", "--out", str(tmp_path), "--duration", "0.5", "--csv-every", "100", "--video"]) == 0
    assert read_video(tmp_path / "paper_a_example4.mp4")[0] == 11


def test_paper_b_videos(tmp_path, video_libs):
    from auv_gym.papers.__main__ import main

    args = ["b", "--out", str(tmp_path), "--duration-scale", "0.005", "--csv-every", "100", "--video"]
    assert main(args) == 0
    assert read_video(tmp_path / "paper_b_case1_afsmc.mp4")[0] == 7  # 0.3 s
    assert read_video(tmp_path / "paper_b_case2_afsmc.mp4")[0] == 19  # 0.9 s


def test_the_dead_band_follows_a_reset_option_config():
    env = make("AUVDepth-v0", scenario="paper")
    env.reset(seed=0)
    narrow = env.render()
    wide_band = {"b_minus": [-20.0, -20.0, -20.0], "b_plus": [20.0, 20.0, 20.0]}
    env.reset(seed=0, options={"config": {"dead_zone": wide_band}})
    wide = env.render()
    # The gauges (bottom quarter) show the wider band; the scene is the same episode start.
    assert (narrow[360:] != wide[360:]).any(axis=2).sum() > 2000
    env.close()


@pytest.mark.parametrize("env_id", ["AUVDepth-v1", "ROVPositioning-v1"])
def test_the_external_force_and_the_conditions_on_are_drawn(env_id):
    # A strong constant current from the start: the external-force arrow must point with the
    # water (the drag on a vehicle at rest pushes it along the current), and the header names it.
    zeros = [[0.0, 0.0]] * (2 if env_id.startswith("AUV") else 3)
    current = {"enabled": True, "initial_range": [[0.5, 0.5], *zeros[1:]], "final_range": [[0.5, 0.5], *zeros[1:]]}
    env = make(env_id, sea={"current": current})
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    renderer = env.unwrapped._frames
    frame = env.render()
    assert_frame(frame)
    assert renderer._conditions.get_text() == "conditions: current"
    arrow = renderer._external
    u, v = float(arrow.U[0]), float(arrow.V[0])
    if env_id.startswith("AUV"):
        assert u > 0 and abs(v) < u  # plot x is along track: the current pushes the hull forward
    else:
        assert v > 0 and abs(u) < v  # plot y is north: a northward current
    calm = make(env_id)
    calm.reset(seed=0)
    calm.render()
    assert calm.unwrapped._frames._conditions.get_text() == ""
    env.close()
    calm.close()


@pytest.mark.parametrize("env_id", ["AUVDepth-v2", "ROVPositioning-v2"])
def test_under_sensing_the_measured_pose_is_drawn_where_the_info_puts_it(env_id):
    env = make(env_id)  # every process on: the sensors too
    env.reset(seed=2)
    for _ in range(25):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    env.render()
    renderer = env.unwrapped._frames
    outline, body = renderer._measured, renderer._body
    assert outline.get_visible() and not np.allclose(info["measured_state"], info["state"])
    # The outline is the body's polygon moved to the measured pose: its centroid's offset from
    # the body's is the measured position's offset from the true one, in the plot's axes.
    shift = outline.get_xy()[:-1].mean(axis=0) - body.get_xy()[:-1].mean(axis=0)
    m, s = np.asarray(info["measured_state"]), np.asarray(info["state"])
    if env_id.startswith("AUV"):  # (along track, depth)
        expected = (m[0] - s[0], m[1] - s[1])
    else:  # (east, north)
        expected = (m[1] - s[1], m[0] - s[0])
    np.testing.assert_allclose(shift, expected, atol=0.05)  # the hulls' rotations differ a little
    plain = make(env_id, sensing={"enabled": False})
    plain.reset(seed=2)
    _, _, _, _, info = plain.step(np.zeros(plain.action_space.shape, np.float32))
    plain.render()
    assert "measured_state" not in info and not plain.unwrapped._frames._measured.get_visible()
    env.close()
    plain.close()
