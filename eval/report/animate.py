"""Episode animations drawn from a recorded trace (PIL), independent of the physics engine.

A frame is drawn from the trace's joint angles with the robot's forward
kinematics (:meth:`envs.models.PlanarChain.joint_positions` of the plant the
episode ran on), so the animation needs no renderer, costs about 2 ms a frame,
and can draw what a camera cannot: the arm's reference pose as a grey *ghost*,
the pendulum's ankle stop (red while link 1 is within 0.5° of it).  Every frame carries the
controller's name, the condition and the simulated time.

Public functions
----------------
:func:`scene_for`        the drawing geometry of an env id + condition kwargs
:func:`frame_indices`    which trace samples become frames (one per ``frame_s``)
:func:`poses`            the world points drawn at one sample (links, ghost)
:func:`episode_gif`      one controller's episode as a GIF
:func:`side_by_side_gif` several episodes of one scenario side by side, one time axis
:func:`render_gifs`      a report's GIFs, in several processes

Frame size: each panel is :data:`PANEL_W` × :data:`PANEL_H` pixels (480 × 480);
a side-by-side GIF is the panels in a row.  Frames are played in real time
(``frame_s`` of simulated time per frame).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from envs.files import atomic_path
from envs.models import PlanarChain, arm_chain
from envs.pendulum import OFF_STOP_MARGIN_DEG as STOP_MARGIN_DEG  # "on the stop": within this of the limit

from envs.scoring import WINDOW_S as BALANCE_WINDOW_S
from ..run.rollout import ARM_ID, PENDULUM_ID, make_env

__all__ = ["PANEL_W", "PANEL_H", "FRAME_S", "AnimationError", "Scene", "scene_for", "frame_indices", "poses",
           "episode_gif", "side_by_side_gif", "render_gifs"]

PANEL_W, PANEL_H = 480, 480          # px per panel
SS = 2                               # supersampling factor (drawn at SS×, reduced: smooth lines)
FRAME_S = {ARM_ID: 0.05, PENDULUM_ID: 0.1}   # s of simulated time per frame (played in real time)

# colours (RGB); the GIF palette is these blended with white at four levels (smooth edges survive)
WHITE, BLACK, GREY, LIGHT = (255, 255, 255), (20, 20, 20), (120, 120, 120), (225, 225, 225)
ROBOT, DIST, GHOST, STOP, WINDOW = (31, 78, 156), (224, 123, 0), (165, 165, 165), (200, 30, 30), (200, 225, 210)
_COLOURS = (WHITE, BLACK, GREY, LIGHT, ROBOT, DIST, GHOST, STOP, WINDOW)


class AnimationError(ValueError):
    """A trace or request the animation cannot draw (named in the message)."""


@dataclass(frozen=True)
class Scene:
    """What is drawn for one env id and condition.

    Attributes
    ----------
    env_id : str
    chain : PlanarChain     the simulated plant (arm: with the payload link when the disturbance is on)
    ghost_chain : PlanarChain | None   the arm without payload, posed at the reference (None: pendulum)
    has_disturbance_link : bool        the last link of ``chain`` is the disturbance link
    ankle_limit : float     rad, the pendulum's stop half-range about the vertical (0 for the arm)
    box : tuple             (x_min, x_max, z_min, z_max) of the drawn world window, m
    """

    env_id: str
    chain: PlanarChain
    ghost_chain: PlanarChain | None
    has_disturbance_link: bool
    ankle_limit: float
    box: tuple


def scene_for(env_id: str, kwargs: Mapping[str, Any] | None = None) -> Scene:
    """The drawing geometry of ``env_id`` made with ``kwargs`` (the episode's condition).

    Makes the env once (no stepping) to read the plant it simulates, so link
    lengths, the payload and the ankle limit follow the condition
    (``params``, ``plant_error``, ``disturbance``).
    """
    if env_id not in FRAME_S:
        raise AnimationError(f"no animation for env id {env_id!r}; known: {sorted(FRAME_S)}")
    env = make_env(env_id, kwargs)
    try:
        u = env.unwrapped
        chain = u.plant_chain
        reach = float(sum(L.length for L in chain.links))
        if env_id == ARM_ID:
            return Scene(env_id, chain, arm_chain(u.plant_params), u.payload is not None, 0.0,
                         (-1.05 * reach, 1.05 * reach, -1.05 * reach, 1.05 * reach))
        return Scene(env_id, chain, None, True, float(u.plant_params.ankle_limit),
                     (-0.75 * reach, 0.75 * reach, -0.32 * reach, 1.08 * reach))
    finally:
        env.close()


def frame_indices(time: np.ndarray, frame_s: float) -> np.ndarray:
    """Trace sample indices drawn as frames: every ``round(frame_s / dt)``-th sample, and the last.

    ``len(frame_indices(t, f)) == ceil((len(t) - 1) / every) + 1`` for a trace of
    uniform step dt.
    """
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or len(time) < 1 or not np.all(np.isfinite(time)):
        raise AnimationError(f"trace 'time' must be a finite 1-D array with samples, got shape {time.shape}")
    if not (math.isfinite(frame_s) and frame_s > 0):
        raise AnimationError(f"frame_s must be > 0 s, got {frame_s!r}")
    if len(time) == 1:
        return np.array([0])
    dt = float(np.median(np.diff(time)))
    every = max(1, int(round(frame_s / dt))) if dt > 0 else 1
    idx = np.arange(0, len(time), every)
    if idx[-1] != len(time) - 1:
        idx = np.append(idx, len(time) - 1)
    return idx


def _check_trace(env_id: str, trace: Mapping) -> None:
    need = ["time", "qpos"] + (["reference", "error"] if env_id == ARM_ID else ["theta_v"])
    missing = [k for k in need if k not in trace]
    if missing:
        raise AnimationError(f"{env_id} trace lacks {missing} (has {sorted(trace)})")
    n = len(trace["time"])
    for k in need[1:]:
        if len(trace[k]) != n:
            raise AnimationError(f"trace {k!r} has {len(trace[k])} samples, 'time' has {n}")


def poses(scene: Scene, trace: Mapping, i: int) -> dict[str, np.ndarray]:
    """World points (x, z), m, drawn at sample ``i``.

    ``robot``: the joints and tip of the robot's links (arm: links 1, 2; pendulum:
    links 1, 2); ``disturbance``: the disturbance link's two ends (absent when it
    is off); arm ``ghost``: the joints and tip of the arm at the reference
    angles θd(t_i) = θ(t_i) + e(t_i).
    """
    q = np.asarray(trace["qpos"][i], dtype=float)
    out: dict[str, np.ndarray] = {}
    if scene.env_id == ARM_ID:
        if scene.has_disturbance_link:
            dq = float(np.asarray(trace.get("disturbance_qpos", np.zeros(len(trace["time"]))))[i])
            pts = scene.chain.joint_positions(np.array([q[0], q[1], dq]))
            out["robot"], out["disturbance"] = pts[:3], pts[2:]
        else:
            out["robot"] = scene.chain.joint_positions(q[:2])
        out["ghost"] = scene.ghost_chain.joint_positions(np.asarray(trace["reference"][i], dtype=float)[:2])
    else:
        pts = scene.chain.joint_positions(q[:3])
        out["robot"], out["disturbance"] = pts[:3], pts[2:]
    return out


# ------------------------------------------------------------------ drawing
_FONT_CACHE: dict[int, Any] = {}


def _font(px: int):
    if px not in _FONT_CACHE:
        try:
            import matplotlib
            path = os.path.join(matplotlib.get_data_path(), "fonts", "ttf", "DejaVuSans.ttf")
            _FONT_CACHE[px] = ImageFont.truetype(path, px)
        except Exception:  # no matplotlib font: Pillow's own
            _FONT_CACHE[px] = ImageFont.load_default(size=px)
    return _FONT_CACHE[px]


def _palette_image() -> Image.Image:
    cols = []
    for c in _COLOURS:
        for a in (1.0, 0.7, 0.45, 0.2):
            cols.append(tuple(int(round(a * x + (1 - a) * 255)) for x in c))
    flat = [v for c in cols for v in c]
    img = Image.new("P", (1, 1))
    img.putpalette(flat + [255] * (768 - len(flat)))
    return img


_PALETTE = None


class _Panel:
    """One episode's frames in a PANEL_W × PANEL_H region at horizontal offset ``x0`` (px).

    The geometry is drawn supersampled (``SS``×) and reduced, the text at 1× on
    the reduced frame (sharp, and a quarter of the cost).
    """

    HEAD, FOOT = 88, 62   # px: header (name, condition, two note lines) and footer (numbers, time bar)

    def __init__(self, scene: Scene, trace: Mapping, controller: str, condition: str, note: str = "",
                 x0: int = 0, y0: int = 0):
        _check_trace(scene.env_id, trace)
        self.s, self.tr = scene, trace
        self.controller, self.condition, self.note = controller, condition, note
        self.t = np.asarray(trace["time"], dtype=float)
        self.x0, self.y0 = x0, y0
        bx0, bx1, bz0, bz1 = scene.box
        w, h = PANEL_W, PANEL_H - self.HEAD - self.FOOT
        self.k = min(w / (bx1 - bx0), h / (bz1 - bz0))          # px per m
        self.ox = x0 + (w - self.k * (bx1 - bx0)) / 2 - self.k * bx0
        self.oz = y0 + self.HEAD + (h - self.k * (bz1 - bz0)) / 2 + self.k * bz1
        self.f_big, self.f_small = _font(17), _font(13)

    def px(self, pts: np.ndarray, scale: int = 1) -> list[tuple[float, float]]:
        """World points (x, z), m -> pixel coordinates (× ``scale``)."""
        pts = np.atleast_2d(pts)
        return [(scale * (self.ox + self.k * x), scale * (self.oz - self.k * z)) for x, z in pts]

    def _chain(self, d, pts, colour, width, dots=True):
        p = self.px(pts, SS)
        d.line(p, fill=colour, width=width * SS, joint="curve")
        if dots:
            r = width * SS * 0.75
            for x, y in p[:-1]:
                d.ellipse([x - r, y - r, x + r, y + r], fill=colour)

    def _dev(self, i):
        return math.degrees(float(self.tr["qpos"][i][0])) - 90.0

    def _on_stop(self, i):
        return abs(self._dev(i)) >= math.degrees(self.s.ankle_limit) - STOP_MARGIN_DEG

    def geometry(self, d: ImageDraw.ImageDraw, i: int) -> None:
        """The robot at sample ``i`` (supersampled image)."""
        s, S = self.s, SS
        P = poses(s, self.tr, i)
        bx, bz = self.px(np.zeros(2), S)[0]
        X0, X1 = self.x0 * S, (self.x0 + PANEL_W) * S
        if s.env_id == ARM_ID:
            d.line([(X0, bz), (X1, bz)], fill=LIGHT, width=S)   # θ1 = 0: the horizontal
            d.rectangle([bx - 14 * S, bz, bx + 14 * S, bz + 16 * S], fill=GREY)
            if "disturbance" in P:
                self._chain(d, P["disturbance"], DIST, 6)
            self._chain(d, P["robot"], ROBOT, 9)
            self._chain(d, P["ghost"], GHOST, 3, dots=False)   # on top: thin where the robot covers it
        else:
            d.rectangle([X0, bz, X1, bz + 10 * S], fill=LIGHT)   # the base plate
            reach = sum(L.length for L in s.chain.links)
            d.line(self.px(np.array([[0.0, 0.0], [0.0, reach]]), S), fill=LIGHT, width=S)   # the vertical
            r = 0.8 * s.chain.links[0].length
            col = STOP if self._on_stop(i) else GREY
            for sgn in (-1.0, 1.0):   # the ankle stop: walls at ±limit from the vertical
                a = math.pi / 2 + sgn * s.ankle_limit
                d.line(self.px(np.array([[0.0, 0.0], [r * math.cos(a), r * math.sin(a)]]), S), fill=col,
                       width=3 * S)
            self._chain(d, P["disturbance"], DIST, 6)
            self._chain(d, P["robot"], ROBOT, 9)

    def static_text(self, d: ImageDraw.ImageDraw) -> None:
        """What every frame shares: name, condition, note, the time bar's track (1× image)."""
        x0, y0 = self.x0, self.y0
        d.text((x0 + 12, y0 + 8), self.controller, fill=BLACK, font=self.f_big)
        d.text((x0 + 12, y0 + 32), self.condition, fill=GREY, font=self.f_small)
        for k, line in enumerate(self.note.splitlines()[:2]):   # "\n" separates the note's lines
            d.text((x0 + 12, y0 + 50 + 17 * k), _fit(d, line, self.f_small, PANEL_W - 24), fill=GREY,
                   font=self.f_small)
        bx0, bx1, by = self._bar()
        d.rectangle([bx0, by, bx1, by + 8], fill=LIGHT)
        if self.s.env_id == PENDULUM_ID:   # the judged window of the success measure
            T = self._T()
            wx = bx0 + (bx1 - bx0) * max(0.0, T - BALANCE_WINDOW_S) / T
            d.rectangle([wx, by, bx1, by + 8], fill=WINDOW)
            d.text((wx, by - 2), f"judged window (last {BALANCE_WINDOW_S:g} s)", fill=GREY, font=self.f_small,
                   anchor="lb")

    def _T(self) -> float:
        return float(self.t[-1]) if self.t[-1] > 0 else 1.0

    def _bar(self):
        return self.x0 + 12, self.x0 + PANEL_W - 12, self.y0 + PANEL_H - 22

    def text(self, d: ImageDraw.ImageDraw, i: int) -> None:
        """The time, the numbers and the time bar's progress at sample ``i`` (1× image)."""
        s, tr, x0, y0 = self.s, self.tr, self.x0, self.y0
        t = float(self.t[i])
        d.text((x0 + PANEL_W - 12, y0 + 8), f"t = {t:5.2f} s", fill=BLACK, font=self.f_big, anchor="ra")
        status = ""
        if s.env_id == ARM_ID:
            e = np.degrees(np.asarray(tr["error"][i], dtype=float))
            e = (e + 180.0) % 360.0 - 180.0
            txt = f"error θd − θ: {e[0]:+.3f}°, {e[1]:+.3f}°"
        else:
            txt = f"θ1 − 90°: {self._dev(i):+6.2f}°   θv: {math.degrees(float(tr['theta_v'][i])):+7.2f}°"
            status = "on the stop" if self._on_stop(i) else ""
        yb = y0 + PANEL_H - 56
        d.text((x0 + 12, yb), txt, fill=BLACK, font=self.f_small)
        if status:
            d.text((x0 + PANEL_W - 12, yb), status, fill=STOP, font=self.f_small, anchor="ra")
        bx0, bx1, by = self._bar()
        d.rectangle([bx0, by, bx0 + (bx1 - bx0) * min(t / self._T(), 1.0), by + 8], fill=ROBOT)


def _fit(d, text: str, font, width: float) -> str:
    """``text`` cut to ``width`` px with an ellipsis."""
    if d.textlength(text, font=font) <= width:
        return text
    while text and d.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def _legend(d, env_id: str, y: int) -> None:
    """A one-line colour key at pixel row ``y`` (1× image)."""
    items = [("robot", ROBOT), ("disturbance link", DIST)]
    items.append(("reference pose (ghost)", GHOST) if env_id == ARM_ID else ("ankle stop (red: on it)", GREY))
    f = _font(12)
    x = 12
    for name, c in items:
        d.line([(x, y + 8), (x + 22, y + 8)], fill=c, width=5)
        d.text((x + 28, y + 1), name, fill=GREY, font=f)
        x += 28 + int(d.textlength(name, font=f)) + 18


class _Rows:
    """An ImageDraw of the supersampled image that also keeps the pixel rows its shapes can reach: the
    y-extent of every point it draws, widened by half a line's width (PIL draws a wide line as the
    polygon and, with ``joint="curve"``, the circles of that width about its points)."""

    def __init__(self, draw: ImageDraw.ImageDraw):
        self.d, self.lo, self.hi = draw, math.inf, -math.inf

    def _reach(self, ys, half: float) -> None:
        self.lo, self.hi = min(self.lo, min(ys) - half), max(self.hi, max(ys) + half)

    def line(self, xy, fill=None, width: int = 1, joint=None) -> None:
        self._reach([y for _, y in xy], width / 2)
        self.d.line(xy, fill=fill, width=width, joint=joint)

    def rectangle(self, xy, fill=None) -> None:
        self._reach((xy[1], xy[3]), 0.0)
        self.d.rectangle(xy, fill=fill)

    def ellipse(self, xy, fill=None) -> None:
        self._reach((xy[1], xy[3]), 0.0)
        self.d.ellipse(xy, fill=fill)

    def band(self, height: int) -> tuple[int, int] | None:
        """The rows [y0, y1) (multiples of SS, within ``height``) that hold everything drawn, with a margin of
        2 SS + 2 px; None if nothing was drawn."""
        if self.lo > self.hi:
            return None
        pad = 2 * SS + 2
        y0 = max(0, int(math.floor((self.lo - pad) / SS)) * SS)
        y1 = min(height, int(math.ceil((self.hi + pad + 1) / SS)) * SS)
        return (y0, y1) if y1 > y0 else None


def _row_runs(alpha: np.ndarray) -> list[tuple[int, int]]:
    """The runs [a, b) of rows of ``alpha`` (an alpha channel) that hold a pixel not fully transparent."""
    used = np.concatenate([[False], alpha.any(axis=1), [False]])
    edges = np.flatnonzero(used[1:] != used[:-1])
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _frames(panels: Sequence[_Panel], idx_per_panel: Sequence[np.ndarray], title: str | None):
    """The frames (palette images) of panels already placed at their offsets.

    Each frame is the geometry drawn on a white supersampled image and reduced, the shared layer (the text
    every frame has) pasted through its alpha, then the frame's own text.  Only what can differ from white
    is worked on, which gives the same pixels: the geometry's rows (:class:`_Rows`: the supersampled image is
    reduced there, the rest of the frame is white as a reduced white image is, and only those rows are
    whitened again for the next frame) and the layer's rows that hold a visible pixel (a fully transparent
    pixel pasted through its alpha leaves the frame's pixel as it is).  The same bytes as drawing, reducing and
    pasting every whole frame (tests/test_outputs.py; the smoke suite's eight GIFs compared file for file), for
    about a fifth less CPU time: 5.8 against 7.2 CPU s for a pendulum and an arm episode and a side-by-side of
    each (best of five, interleaved).  A drawing call of :meth:`_Panel.geometry` other than ``line``,
    ``rectangle`` and ``ellipse`` needs its rows in :class:`_Rows` first.
    """
    global _PALETTE
    if _PALETTE is None:
        _PALETTE = _palette_image()
    n = max(len(ix) for ix in idx_per_panel)
    head = panels[0].y0
    W, H = PANEL_W * len(panels), PANEL_H + head + 22
    # the layer every frame shares (text is the costly part), pasted through its alpha
    layer = Image.new("RGBA", (W, H), WHITE + (0,))
    dl = ImageDraw.Draw(layer)
    if title:
        dl.text((W / 2, 5), title, fill=BLACK, font=_font(15), anchor="ma")
    for k, p in enumerate(panels):
        p.static_text(dl)
        if k:
            dl.line([(p.x0, head), (p.x0, head + PANEL_H)], fill=LIGHT, width=2)
    _legend(dl, panels[0].s.env_id, head + PANEL_H)
    strips = [(a, layer.crop((0, a, W, b))) for a, b in _row_runs(np.asarray(layer.getchannel("A")))]
    big = Image.new("RGB", (W * SS, H * SS), WHITE)   # white again after each frame (below)
    white = Image.new("RGB", (W, H), WHITE)
    out = []
    for f in range(n):
        dg = _Rows(ImageDraw.Draw(big))
        rows = [int(ix[min(f, len(ix) - 1)]) for ix in idx_per_panel]
        for p, i in zip(panels, rows):
            p.geometry(dg, i)
        im = white.copy()
        band = dg.band(H * SS)
        if band is not None:
            y0, y1 = band
            im.paste(big.reduce(SS, box=(0, y0, W * SS, y1)), (0, y0 // SS))
            big.paste(WHITE, (0, y0, W * SS, y1))
        for a, strip in strips:
            im.paste(strip, (0, a), strip)
        d = ImageDraw.Draw(im)
        for p, i in zip(panels, rows):
            p.text(d, i)
        out.append(im.quantize(palette=_PALETTE, dither=Image.Dither.NONE))
    return out


def _write_gif(path, frames: Sequence[Image.Image], frame_ms: int) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=list(frames[1:]), duration=frame_ms,
                       loop=0, optimize=False, disposal=1)
    return path


def episode_gif(path, scene: Scene, trace: Mapping, controller: str, condition: str, note: str = "",
                frame_s: float | None = None) -> Path:
    """One episode as a looping GIF, one frame per ``frame_s`` of simulated time (default FRAME_S)."""
    frame_s = FRAME_S[scene.env_id] if frame_s is None else float(frame_s)
    p = _Panel(scene, trace, controller, condition, note)
    idx = frame_indices(p.t, frame_s)
    return _write_gif(path, _frames([p], [idx], None), int(round(1000 * frame_s)))


def side_by_side_gif(path, scene: Scene, episodes: Sequence[Mapping], condition: str, title: str = "",
                     frame_s: float | None = None) -> Path:
    """Episodes of one scenario in a row, on one time axis.

    ``episodes``: dicts with ``trace``, ``controller`` and optionally ``note``.
    Frame f shows every panel at the same simulated time (an episode that ended
    earlier holds its last frame).
    """
    if not episodes:
        raise AnimationError("side_by_side_gif needs at least one episode")
    frame_s = FRAME_S[scene.env_id] if frame_s is None else float(frame_s)
    head = 26 if title else 0
    panels = [_Panel(scene, e["trace"], e["controller"], condition, e.get("note", ""), x0=k * PANEL_W, y0=head)
              for k, e in enumerate(episodes)]
    t_ref = max((p.t for p in panels), key=len)
    idx0 = frame_indices(t_ref, frame_s)
    idxs = [np.minimum(np.searchsorted(p.t, t_ref[idx0] - 1e-9), len(p.t) - 1) for p in panels]
    return _write_gif(path, _frames(panels, idxs, title or None), int(round(1000 * frame_s)))


_RENDER = {"episode": episode_gif, "side_by_side": side_by_side_gif}


def _render_one(task) -> Path:
    kind, args, kwargs = task
    return _RENDER[kind](*args, **kwargs)


def render_gifs(tasks: Sequence[tuple[str, tuple, dict]], workers: int = 1) -> list[Path]:
    """Write the GIFs of ``tasks``, each ``(kind, args, kwargs)`` of :func:`episode_gif` (kind ``"episode"``) or
    :func:`side_by_side_gif` (``"side_by_side"``), in up to ``workers`` processes ('spawn'); returns their paths
    in order.

    A GIF costs about 1.4 CPU s (200 frames of the pendulum or 160 of the arm) and a report has one per
    controller and scenario, so they are most of a report's time; they are drawn apart from each other, and
    each file is the same bytes whatever the worker count (the same code on the same trace; tested)."""
    tasks = list(tasks)
    bad = sorted({t[0] for t in tasks} - set(_RENDER))
    if bad:
        raise AnimationError(f"unknown GIF kind(s) {bad}; known: {sorted(_RENDER)}")
    if workers <= 1 or len(tasks) <= 1:
        return [_render_one(t) for t in tasks]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(min(int(workers), len(tasks)), mp_context=mp.get_context("spawn")) as pool:
        return list(pool.map(_render_one, tasks))
