"""Pieces shared by the renderers: a fixed-size Agg canvas that redraws only what
moves, the on-screen window of ``render_mode="human"``, dead-band gauges and arrows.

Frames are ``WIDTH x HEIGHT`` = 640 x 480 RGB, uint8, C-contiguous. Each renderer
builds its figure once. A frame restores the cached static background (axes, ticks,
labels, legends) and draws the *animated* artists over it, so it costs a few
milliseconds; when a view has to move (the vehicle leaves it) the renderer calls
:meth:`Renderer.invalidate` and the next frame redraws everything once. Text is by far
the costliest artist (matplotlib lays out and renders it glyph by glyph), so labels
are static and only the numbers of a :class:`Readout` are redrawn.
"""

from __future__ import annotations

import time
import warnings
import weakref
from collections.abc import Sequence
from typing import Any

import numpy as np

from auv_gym.envs._native import has_display

WIDTH, HEIGHT, DPI = 640, 480, 100

COMMAND = "#9ecae1"  # commanded: light blue outline / arrow
APPLIED = "#08519c"  # applied (after the dead zone): dark blue fill / arrow
BAND = "#fdd0a2"  # dead band [b-, b+]: light orange
ALERT = "#d62728"  # inside the dead band (command nonzero, nothing applied)
REFERENCE = "#2ca02c"
VEHICLE = "#505050"
EXTERNAL = "#7b3294"  # the external force: disturbance, sea and payload
MEASURED = "#e6550d"  # under sensing: the vehicle where the controllers see it (dashed outline)
SMALL = 7

_NON_INTERACTIVE = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}


def in_dead_band(command: Any, applied: Any) -> np.ndarray:
    """Channels whose command is nonzero but whose applied value is exactly zero."""
    command, applied = np.asarray(command, float), np.asarray(applied, float)
    return (command != 0.0) & (applied == 0.0)


def active_conditions(config: dict[str, Any]) -> str:
    """The realistic conditions ``config`` switches on, for a frame's header line
    ("" when none): the actuator lag, sensing, each event and each part of the sea."""
    on = []
    if config.get("actuator_dynamics", {}).get("enabled"):
        on.append("actuator lag")
    if config.get("sensing", {}).get("enabled"):
        on.append("sensing (controllers see estimates)")
    for section in ("events", "sea"):
        for name, part in config.get(section, {}).items():
            if isinstance(part, dict) and part.get("enabled"):
                on.append(name.replace("_", " "))
    return "conditions: " + ", ".join(on) if on else ""


def log_length(value: Any, full: Any, length: float, knee: float = 1.0) -> np.ndarray:
    """Signed arrow length ``length * log(1 + |v|/knee) / log(1 + full/knee)``, at most ``length``:
    forces of 1 N and of 100 N both stay visible."""
    v = np.asarray(value, float)
    out = np.sign(v) * length * np.log1p(np.abs(v) / knee) / np.log1p(np.asarray(full, float) / knee)
    return np.clip(np.nan_to_num(out), -length, length)


def follow(center: float, half: float, values: Sequence[float], margin: float) -> float | None:
    """A new centre for a 1-D view ``center +- half`` when one of ``values`` (the vehicle first)
    comes within ``margin`` of its edges, else None: all values centred when they fit; when they
    do not, the vehicle, and only once it leaves the view (so the view does not move every frame)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    inner = (center - half + margin, center + half - margin)
    lo, hi = float(v.min()), float(v.max())
    if inner[0] <= lo and hi <= inner[1]:
        return None
    if hi - lo <= 2.0 * (half - margin):
        return 0.5 * (lo + hi)
    return None if inner[0] <= v[0] <= inner[1] else float(v[0])


def rotate(points: np.ndarray, angle: float) -> np.ndarray:
    """Rows (a, b) rotated by ``angle``: (a cos - b sin, a sin + b cos)."""
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


class Window:
    """The on-screen window of ``render_mode="human"``: shows each frame, paced to real time."""

    @classmethod
    def open(cls, fps: float) -> Window | None:
        """A window, or ``None`` with a warning where none can open (no display, or a
        non-interactive matplotlib backend): the env then simulates and renders nothing,
        as matplotlib's ``show()`` does on such a backend, so code written on a desktop
        runs on a server. Python's default filter shows the warning once per process."""
        why = None
        if not has_display():
            why = "$DISPLAY is not set"
        else:
            import matplotlib

            backend = matplotlib.get_backend().lower()
            if backend in _NON_INTERACTIVE or "inline" in backend:
                why = f"the matplotlib backend {backend!r} is not interactive (install tkinter or PyQt, or set MPLBACKEND)"
        if why is not None:
            warnings.warn(
                f"render_mode='human' shows no window: {why}. The env runs and render() returns None; use "
                "render_mode='rgb_array' (render() returns the frame) or gymnasium.wrappers.RecordVideo to see it",
                UserWarning,
                stacklevel=4,
            )
            return None
        return cls(fps)

    def __init__(self, fps: float) -> None:
        import matplotlib.pyplot as plt

        self._plt = plt
        self._fig = plt.figure(figsize=(WIDTH / DPI, HEIGHT / DPI), dpi=DPI)
        ax = self._fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        self._image = ax.imshow(np.zeros((HEIGHT, WIDTH, 3), np.uint8), interpolation="nearest")
        self._period = 1.0 / fps
        self._due = 0.0
        plt.show(block=False)

    def show(self, frame: np.ndarray) -> None:
        if not self._plt.fignum_exists(self._fig.number):
            return  # the user closed the window; keep simulating
        self._image.set_data(frame)
        self._fig.canvas.draw_idle()
        now = time.perf_counter()
        self._fig.canvas.start_event_loop(max(self._due - now, 1e-3))
        self._due = max(self._due, now) + self._period

    def close(self) -> None:
        self._plt.close(self._fig)


class Renderer:
    """Base of the env renderers (see ``auv_gym.envs._native``): the env calls
    :meth:`reset` and :meth:`step` with each observation and info, :meth:`frame` for
    ``render()``, :meth:`show` in human mode and :meth:`close`. ``caption`` (for example
    the policy's name) is appended to the title.

    A subclass implements :meth:`restart` (a new episode, with the episode's resolved
    configuration: ``reset(options=...)`` may change dead zones or preview times),
    :meth:`record` (every reset and step: keep the history, cheaply) and :meth:`update`
    (move the artists to the latest observation and info; run only when a frame is
    asked for, so an env that never renders pays almost nothing)."""

    def __init__(self, env: Any, title: str = "") -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self._window = Window.open(env.metadata["render_fps"]) if env.render_mode == "human" else None
        self._env = weakref.ref(env)
        self.figure = Figure(figsize=(WIDTH / DPI, HEIGHT / DPI), dpi=DPI)
        self._agg = FigureCanvasAgg(self.figure)
        self._animated: list[Any] = []
        self._latest: tuple[np.ndarray, dict[str, Any]] | None = None
        self.overlays: list[Readout] = []
        self._background: Any = None
        self._title = self._heading(env, title)
        self._title_text = self.figure.text(0.01, 0.985, self._title, fontsize=8.5, va="top", weight="bold")
        self._conditions = self.figure.text(0.99, 0.958, active_conditions(env.config), fontsize=SMALL,
                                            va="top", ha="right", color=EXTERNAL)
        self._caption = ""

    @staticmethod
    def _heading(env: Any, detail: str) -> str:
        """"<env id>, base controller <name>" (+ ``detail``): the id once ``make`` has set
        the spec (at reset), the base controller as the user named it (a tuned preset too)."""
        spec = getattr(env, "spec", None)
        name = spec.id if spec is not None else type(env).__name__
        base = getattr(env, "_make_config", {}).get("base_controller") or env.config.get("base_controller")
        if base not in (None, "none"):
            name += f", base controller {base}"
        return f"{name}, {detail}" if detail else name

    @property
    def caption(self) -> str:
        return self._caption

    @caption.setter
    def caption(self, text: str) -> None:
        self._caption = text
        self._title_text.set_text(f"{self._title}: {text}" if text else self._title)
        self.invalidate()

    def animate(self, artist: Any) -> Any:
        """Mark ``artist`` as moving: drawn every frame over the cached background."""
        artist.set_animated(True)
        self._animated.append(artist)
        return artist

    def invalidate(self) -> None:
        """The static part changed (limits, ticks): redraw it at the next frame."""
        self._background = None

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        env = self._env()
        if env is not None:
            self.restart(env.config)
            self._conditions.set_text(active_conditions(env.config))
            self._title = self._heading(env, "")
            self.caption = self._caption
        self.invalidate()
        self.step(obs, info)

    def step(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        self.record(obs, info)
        self._latest = (obs, info)

    def frame(self) -> np.ndarray:
        """The current frame, uint8 (HEIGHT, WIDTH, 3)."""
        if self._latest is not None:
            self.update(*self._latest)
            self._latest = None
        if self._background is None:
            self._agg.draw()
            self._background = self._agg.copy_from_bbox(self.figure.bbox)
        else:
            self._agg.restore_region(self._background)
        for artist in self._animated:
            self.figure.draw_artist(artist)
        frame = np.ascontiguousarray(np.asarray(self._agg.buffer_rgba())[..., :3])
        for overlay in self.overlays:
            overlay.paint(frame)
        return frame

    def show(self) -> None:
        if self._window is not None:
            self._window.show(self.frame())

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None

    def restart(self, config: dict[str, Any]) -> None:
        raise NotImplementedError

    def record(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        raise NotImplementedError

    def update(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        raise NotImplementedError

    def arrows(self, ax: Any, n: int, color: str, width: float) -> Any:
        """``n`` animated arrows in data units (``set_offsets`` / ``set_UVC``)."""
        z = np.zeros(n)
        q = ax.quiver(z, z, z, z, angles="xy", scale_units="xy", scale=1.0, color=color, units="dots",
                      width=width, headwidth=3.0, headlength=3.5, headaxislength=3.0, minlength=0.0, zorder=4)
        return self.animate(q)


class Readout:
    """One line of ``label value unit`` fields in monospace, baseline at figure height ``y``.

    The labels are drawn once by matplotlib. The numbers change every frame, and
    matplotlib renders text glyph by glyph (about 0.1 ms a character), so they are pasted
    into the frame from glyph masks rendered once, right-aligned in ``width`` characters.
    """

    CHARS = " 0123456789+-.naif"

    def __init__(self, renderer: Renderer, y: float, fields: Sequence[tuple[str, str, int, str]]) -> None:
        fig = renderer.figure
        style = {"fontsize": 8, "family": "monospace", "va": "baseline"}
        template, ends = "", []
        for label, _fmt, width, unit in fields:
            template += f"{label} "
            ends.append(len(template) + width)
            template += " " * width + f" {unit}   "
        fig.text(0.01, y, template.rstrip(), **style)
        probe = fig.text(0, 0, "0" * 20, **style)
        advance = probe.get_window_extent(renderer._agg.get_renderer()).width / 20
        probe.remove()
        self._formats = [f[1] for f in fields]
        self._ends = [int(round(0.01 * WIDTH + e * advance)) for e in ends]
        self._atlas, self._baseline = self._glyphs(int(np.ceil(advance)), style)
        self._top = int(round(HEIGHT * (1 - y))) - self._baseline
        self._strings = [""] * len(fields)
        renderer.overlays.append(self)

    def _glyphs(self, cell: int, style: dict[str, Any]) -> tuple[np.ndarray, int]:
        """Masks (len(CHARS), rows, cell) uint8 of the characters, and the baseline row."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        rows, baseline, n = 16, 12, len(self.CHARS)
        fig = Figure(figsize=(n * cell / DPI, rows / DPI), dpi=DPI)
        for k, char in enumerate(self.CHARS):
            fig.text(k / n, 1 - baseline / rows, char, **style)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        ink = 255 - np.asarray(canvas.buffer_rgba())[:, :, 0]
        return np.ascontiguousarray(ink.reshape(rows, n, cell).transpose(1, 0, 2)), baseline

    def update(self, *values: float) -> None:
        self._strings = [fmt.format(v) for fmt, v in zip(self._formats, values)]

    def paint(self, frame: np.ndarray) -> None:
        """Black numbers into ``frame`` (HEIGHT, WIDTH, 3) uint8, in place."""
        index = {c: k for k, c in enumerate(self.CHARS)}
        for end, text in zip(self._ends, self._strings):
            if not text:
                continue
            glyphs = self._atlas[[index.get(c, 0) for c in text]]
            ink = glyphs.transpose(1, 0, 2).reshape(glyphs.shape[1], -1)
            ink = ink[:, max(0, ink.shape[1] - end) :]
            region = frame[self._top : self._top + ink.shape[0], end - ink.shape[1] : end]
            region[...] = region.astype(np.uint16) * (255 - ink[..., None]) // 255


class DeadBandGauges:
    """Per channel on a symlog axis: the command (outline bar), the applied value (filled
    bar) and the channel's dead band [lo, hi] (shaded). A channel inside its dead band
    (command nonzero, nothing applied) gets a red dot by its label. Rows top to bottom,
    or columns left to right when ``vertical``."""

    def __init__(self, renderer: Renderer, ax: Any, labels: Sequence[str], limit: float,
                 vertical: bool = False) -> None:
        from matplotlib.collections import PolyCollection
        from matplotlib.ticker import FixedLocator, FuncFormatter

        self._vertical = vertical
        self._limit = float(limit)
        n = len(labels)
        self._index = np.arange(n, dtype=float)
        value_axis, across = (ax.yaxis, ax.set_xlim) if vertical else (ax.xaxis, ax.set_ylim)
        (ax.set_yscale if vertical else ax.set_xscale)("symlog", linthresh=1.0, linscale=0.6)
        (ax.set_ylim if vertical else ax.set_xlim)(-self._limit, self._limit)
        powers = 10.0 ** np.arange(1 if vertical else 0, np.floor(np.log10(self._limit)) + 1)
        value_axis.set_major_locator(FixedLocator(np.r_[-powers[::-1], 0.0, powers]))
        value_axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        value_axis.set_minor_locator(FixedLocator([]))
        across(*((-0.6, n - 0.4) if vertical else (n - 0.4, -0.6)))
        (ax.set_xticks if vertical else ax.set_yticks)([])
        ax.tick_params(labelsize=SMALL)
        self._title = ax.figure.text(0.01, ax.get_position().y1 + 0.012, "", fontsize=SMALL, va="bottom")
        ax.grid(True, axis="y" if vertical else "x", lw=0.4, alpha=0.5)
        (ax.axhline if vertical else ax.axvline)(0.0, color="k", lw=0.6)
        self._band = ax.add_collection(PolyCollection(self._bars(0, 0, 0.46), facecolors=BAND, linewidths=0))
        self._command = renderer.animate(ax.add_collection(
            PolyCollection(self._bars(0, 0, 0.36), facecolors="none", edgecolors=COMMAND, linewidths=1.6)))
        self._applied = renderer.animate(ax.add_collection(
            PolyCollection(self._bars(0, 0, 0.2), facecolors=APPLIED, linewidths=0)))
        where = ax.get_xaxis_transform() if vertical else ax.get_yaxis_transform()
        for i, text in enumerate(labels):
            if vertical:
                ax.text(i, -0.04, text, transform=where, ha="center", va="top", fontsize=SMALL)
            else:
                ax.text(-0.035, i, text, transform=where, ha="right", va="center", fontsize=SMALL)
        dots = ax.plot([], [], "o", color=ALERT, ms=5, transform=where, clip_on=False)
        self._dots = renderer.animate(dots[0])

    def _bars(self, a: Any, b: Any, half: float) -> np.ndarray:
        """Rectangles (n, 4, 2) spanning [a, b] along the value axis, +-half across it."""
        a, b = np.broadcast_to(a, self._index.shape), np.broadcast_to(b, self._index.shape)
        across = self._index[:, None] + half * np.array([-1.0, 1.0, 1.0, -1.0])
        value = np.stack([a, a, b, b], axis=1)
        return np.stack([across, value] if self._vertical else [value, across], axis=2)

    def set_band(self, lo: Any, hi: Any, title: str) -> None:
        """The shaded dead bands and the title (static: the caller invalidates the background)."""
        self._band.set_verts(self._bars(np.asarray(lo, float), np.asarray(hi, float), 0.46))
        self._title.set_text(title)

    def update(self, command: Any, applied: Any) -> np.ndarray:
        """Draw ``command`` and ``applied``; returns the in-dead-band mask."""
        band = in_dead_band(command, applied)
        c = np.clip(np.nan_to_num(np.asarray(command, float)), -self._limit, self._limit)
        a = np.clip(np.nan_to_num(np.asarray(applied, float)), -self._limit, self._limit)
        self._command.set_verts(self._bars(0.0, c, 0.36))
        self._applied.set_verts(self._bars(0.0, a, 0.2))
        where = self._index[band]
        if self._vertical:
            self._dots.set_data(where + 0.25, np.full(where.size, -0.1))
        else:
            self._dots.set_data(np.full(where.size, -0.017), where)
        return band
