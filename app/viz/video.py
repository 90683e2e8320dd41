"""MP4 videos of a physics run folder, rendered offscreen by MuJoCo (docs/architecture.md §8).

The recorded poses (trajectories.npz ``poses``, at ``frame_rate`` Hz) are replayed on the
run's floor model: per frame each robot's x, y and yaw joints are set from its pose and
``mj_forward`` places the bodies; one ``mujoco.Renderer`` renders every frame and
imageio-ffmpeg writes them.  Trajectories follow one another (batch by batch), one frame
per recorded pose, so a video has ``D * frames`` frames and plays in real time at the
default fps (the frame rate of the poses).  A caption band on top says which batch,
trajectory and step a frame shows and which colour is which robot (``labels=False``
leaves it out).

By default a video is a preview that starts fast: the last batch only, every ``stride``-th
frame with the stride chosen ("auto") so that at most FRAME_BUDGET frames are rendered
(about 45 s of software rendering at 640 x 480 on two cores), but never fewer than
LEAST_FRAMES_PER_MOVE frames a move; where even that is too many, the batch's first
trajectories that fit.  ``batches="all"`` (or a list) renders every trajectory of those
batches, at the automatic stride unless one is given.

``MUJOCO_GL`` is read once, when mujoco is imported: this module sets it to ``egl``
unless it is set already, so import it (or set ``MUJOCO_GL=egl``) before anything else
imports mujoco.  Where no offscreen context can be made (no EGL, or mujoco imported
before with ``MUJOCO_GL=disable`` or with the default GLFW and no display),
:class:`RenderUnavailable` says so in one line.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from proactive.atomic import atomic_path  # noqa: E402
from proactive.config import ScenarioError  # noqa: E402

try:
    import mujoco
except Exception as _err:  # the EGL (or OSMesa) library is missing: the import fails
    mujoco = None
    _IMPORT_ERROR: Exception | None = _err
else:
    _IMPORT_ERROR = None

__all__ = ["FRAME_BUDGET", "RenderUnavailable", "Selection", "caption", "check_rendering",
           "select_frames", "write_video"]

FRAME_BUDGET = 400
"""Frames the automatic stride renders at most: 0.11 s a frame at 640 x 480 with MuJoCo's
software (EGL) renderer on this project's 2-core machine under load, so about 45 s, plus
about 3 s to start."""
LEAST_FRAMES_PER_MOVE = 4
"""The automatic stride keeps at least this many frames of each grid move."""


class RenderUnavailable(ScenarioError):
    """No offscreen OpenGL context (MuJoCo's Renderer cannot run here)."""


def check_rendering(where: str = "video") -> None:
    """Raise RenderUnavailable unless mujoco.Renderer works (a 16 x 16 test render)."""
    hint = "set MUJOCO_GL=egl (with EGL installed) before mujoco is first imported"
    if mujoco is None:
        raise RenderUnavailable(where, "MUJOCO_GL", "cannot import mujoco with MUJOCO_GL="
                                f"{os.environ.get('MUJOCO_GL')}: {_IMPORT_ERROR}; {hint}")
    from proactive.sim.render import offscreen_problem

    problem = offscreen_problem()
    if problem is not None:
        raise RenderUnavailable(where, "MUJOCO_GL", problem)


@dataclass(frozen=True)
class Selection:
    """What a video shows: trajectories ``trajs`` (indices over the run) at every
    ``stride``-th recorded frame, and ``what`` says so in words (for the progress bar)."""

    trajs: np.ndarray
    stride: int
    what: str

    def frames(self, per_trajectory: int) -> int:
        """Frames rendered, with ``per_trajectory`` recorded frames a trajectory."""
        return len(range(0, len(self.trajs) * per_trajectory, self.stride))


def _batch_numbers(batches: Sequence[int] | str, nb: int, where: str) -> list[int]:
    """1-based batch numbers from "last", "all" or a list of them."""
    if batches == "last":
        return [nb]
    if batches == "all":
        return list(range(1, nb + 1))
    if isinstance(batches, str) or not isinstance(batches, Sequence) or not all(
            isinstance(b, int) and not isinstance(b, bool) for b in batches):
        raise ScenarioError(where, "batches", f'must be "last", "all" or batch numbers, '
                            f"got {batches!r}")
    bad = [b for b in batches if not 1 <= b <= nb]
    if bad or not batches:
        raise ScenarioError(where, "batches", f"batches are 1..{nb}, got {bad or 'none'}")
    return list(batches)


def _batch_words(chosen: list[int], nb: int) -> str:
    if len(chosen) == 1:
        return f"batch {chosen[0]}/{nb}"
    if chosen == list(range(chosen[0], chosen[-1] + 1)):
        return f"batches {chosen[0]}-{chosen[-1]}/{nb}"
    return f"{len(chosen)} of {nb} batches"


def select_frames(run, batches: Sequence[int] | str = "last", stride: int | str = "auto",
                  budget: int = FRAME_BUDGET) -> Selection:
    """The trajectories and stride of a video of ``run`` (proactive.viz.replay.load_run).

    batches: "last" (the default), "all", or 1-based batch numbers.  stride: a number
    >= 1, or "auto": the least stride that renders at most ``budget`` frames, but at most
    a quarter of a move's frames (LEAST_FRAMES_PER_MOVE); for batches="last" the batch's
    first trajectories are kept where that stride still renders more than ``budget``.
    """
    where = str(run.folder)
    nb = len(run.bounds) - 1
    chosen = _batch_numbers(batches, nb, where)
    trajs = np.concatenate([np.arange(run.bounds[b - 1], run.bounds[b]) for b in chosen])
    F = run.poses.shape[1]
    if stride != "auto" and not (isinstance(stride, int) and not isinstance(stride, bool)
                                 and stride >= 1):
        raise ScenarioError(where, "stride", f'must be >= 1 or "auto", got {stride!r}')
    if stride == "auto":
        per_move = (F - 1) / max(run.scenario.loop.length, 1)
        most = max(1, int(per_move // LEAST_FRAMES_PER_MOVE))
        stride = min(most, max(1, math.ceil(len(trajs) * F / budget)))
        if batches == "last" and len(trajs) * F > budget * stride:
            trajs = trajs[:max(1, budget * stride // F)]
    count = int(run.bounds[chosen[0]] - run.bounds[chosen[0] - 1])
    kept = (f"trajectories 1-{len(trajs)} of {count}" if len(chosen) == 1 and len(trajs) < count
            else f"{len(trajs)} trajectories")
    step = "every frame" if stride == 1 else f"every {_ordinal(stride)} frame"
    return Selection(trajs, stride, f"{_batch_words(chosen, nb)}, {kept}, {step}")


def _ordinal(k: int) -> str:
    tail = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{tail}"


def caption(run, traj: int, frame: int) -> str:
    """The caption of recorded frame ``frame`` of trajectory ``traj`` (0-based, over the
    whole run): ``"batch 2/10  trajectory 3/5  step 4/12"``.  Step k is the k-th move,
    from its first frame to the frame before the next move starts; the last frame is the
    last step's."""
    batch = int(np.searchsorted(run.bounds, traj, side="right"))  # 1-based
    first, count = int(run.bounds[batch - 1]), int(run.bounds[batch] - run.bounds[batch - 1])
    moves = run.scenario.loop.length
    per_move = (run.poses.shape[1] - 1) / max(moves, 1)
    step = min(moves, int(frame // per_move) + 1)
    return (f"batch {batch}/{len(run.bounds) - 1}  trajectory {traj - first + 1}/{count}  "
            f"step {step}/{moves}")


class _Labeller:
    """Draws a caption band (text on the left, the robots' colours on the right) over the
    top of (H, W, 3) uint8 frames."""

    def __init__(self, width: int, height: int, robots: tuple[str, ...]):
        from PIL import ImageFont

        from proactive.sim.physics import ROBOT1_RGB, ROBOT2_RGB

        self.size = max(10, height // 30)
        self.band = self.size + self.size // 2
        try:
            self.font = ImageFont.load_default(size=self.size)
        except TypeError:  # Pillow without FreeType: the fixed bitmap font
            self.font = ImageFont.load_default()
        colours = {"robot1": ROBOT1_RGB, "robot2": ROBOT2_RGB}
        self.legend = [(r, tuple(int(255 * c) for c in colours[r])) for r in robots]

    def __call__(self, frame: np.ndarray, text: str) -> np.ndarray:
        from PIL import Image, ImageDraw

        img = Image.fromarray(frame)
        draw = ImageDraw.Draw(img)
        w, pad = img.width, self.size // 4
        draw.rectangle([0, 0, w, self.band], fill=(20, 20, 20))
        draw.text((pad * 2, pad), text, font=self.font, fill=(240, 240, 240))
        x = w - pad * 2
        for name, rgb in reversed(self.legend):
            x -= int(draw.textlength(name, font=self.font))
            draw.text((x, pad), name, font=self.font, fill=(240, 240, 240))
            x -= self.size + pad
            draw.rectangle([x, pad + 1, x + self.size - 2, pad + self.size - 1], fill=rgb)
            x -= 2 * self.size
        return np.asarray(img)


def write_video(run_dir: str | os.PathLike, mp4_path: str | os.PathLike | None = None, *,
                width: int = 640, height: int = 480, fps: float | None = None,
                camera: str = "top", batches: Sequence[int] | str = "last",
                stride: int | str = "auto", labels: bool = True, quiet: bool = False) -> Path:
    """Render a physics run folder's recorded poses to an MP4 (default RUN_DIR/video.mp4).

    width, height: frame sides in pixels, positive multiples of 16 (imageio-ffmpeg's macro
    block; other sizes would be rescaled).  fps: default the poses' frame rate over the
    stride (real time).  camera: one of CAMERAS.  batches, stride: what is rendered
    (:func:`select_frames`: by default the last batch, at most FRAME_BUDGET frames).
    labels: draw the caption band (batch, trajectory, step; the robots' colours); the
    progress bar names what is rendered.
    Bad input raises ScenarioError; no offscreen GL raises RenderUnavailable.  The file is
    written under a temporary name and renamed when complete.
    """
    import imageio.v2 as imageio
    from tqdm import tqdm

    from proactive.sim.render import CAMERAS, floor_camera
    from proactive.viz.replay import load_run

    for key, v in (("width", width), ("height", height)):
        if not (isinstance(v, int) and v > 0 and v % 16 == 0):
            raise ScenarioError(str(run_dir), key, f"must be a positive multiple of 16, got {v}")
    if camera not in CAMERAS:
        raise ScenarioError(str(run_dir), "camera", f"must be one of {', '.join(CAMERAS)}, "
                            f"got {camera!r}")
    if fps is not None and not fps > 0:
        raise ScenarioError(str(run_dir), "fps", f"must be > 0, got {fps}")
    run = load_run(run_dir)
    pick = select_frames(run, batches, stride)
    trajs, stride = pick.trajs, pick.stride
    out = Path(mp4_path) if mp4_path is not None else run.folder / "video.mp4"
    check_rendering(str(run.folder))

    model, pf = run.physics.model, run.physics
    model.vis.global_.offwidth, model.vis.global_.offheight = width, height
    # a 4096-pixel shadow map costs 3x the frame on a software GL; 2048 looks the same here
    model.vis.quality.shadowsize = min(int(model.vis.quality.shadowsize), 2048)
    data = mujoco.MjData(model)
    cam = floor_camera(camera, model, run.physics.grid)
    poses = run.poses[trajs]  # (D', F, R, 3)
    frames = poses.reshape(-1, *poses.shape[2:])[::stride]  # every stride-th recorded frame
    index = np.arange(len(trajs) * poses.shape[1])[::stride]  # their (trajectory, frame)
    label = _Labeller(width, height, run.robots) if labels else None
    if not out.suffix:
        out = out.with_suffix(".mp4")
    F = poses.shape[1]
    with atomic_path(out) as tmp:
        renderer = mujoco.Renderer(model, height, width)
        writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", codec="libx264",
                                    fps=fps or run.frame_rate / stride, macro_block_size=16,
                                    quality=7)
        try:
            bar = tqdm(frames, desc=f"video: {pick.what}", unit="frame", disable=quiet,
                       file=sys.stderr, leave=False)  # at once: it names what is rendered
            for i, pose in zip(index, bar, strict=True):
                data.qpos[:] = model.qpos0
                pf.pose_qpos(data.qpos, pose)
                mujoco.mj_forward(model, data)
                if camera == "track":
                    cam.lookat[:2] = pose[-1, :2]  # robot2 (the last robot)
                renderer.update_scene(data, camera=cam)
                frame = renderer.render()
                if label is not None:
                    d, f = divmod(int(i), F)
                    frame = label(frame, caption(run, int(trajs[d]), f))
                writer.append_data(frame)
        finally:
            writer.close()
            renderer.close()
    return out
