"""Replays (docs/architecture.md §8): the self-contained MeshCat page of a physics run, what
headless Chromium shows of it at two times, the live server on 127.0.0.1, and bad input."""

from __future__ import annotations

import base64
import json
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import ROOT, proactive

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

# 3 x 3, two robots: robot1 from 8 to 0, robot2 from 6 to 2; 2 batches of 2 trajectories
TWO = """name = "replay-test"
[floor]
rows = 3
cols = 3
slip = 0.0
[physics]
calibration_samples = 30
cache = ""
[robot2]
policy = "goal"
goal = 2
start = 6
temperature = 0.5
[robot1]
start = 8
goal = 0
planner = "vi"
[inference]
kernels = [0, 2, 6, 8]
sigma = 2.0
mobile_kernel = true
[loop]
algorithm = "multi"
batches = 2
trajectories = 2
length = 3
backend = "physics"
"""



def make_physics_run(folder: Path) -> Path:
    (folder / "two.toml").write_text(TWO)
    r = proactive("run", folder / "two.toml", "--out", folder / "run", "--quiet")
    assert r.returncode == 0, r.stderr
    return folder / "run"


@pytest.fixture(scope="module")
def physics_run(tmp_path_factory) -> Path:
    return make_physics_run(tmp_path_factory.mktemp("replay"))


def commands(page: str) -> list[dict]:
    """The MeshCat commands inlined in a replay page, decoded."""
    import umsgpack

    block = page[page.index("var commands = ["):]
    block = block[:block.index("];")]
    return [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r'"([A-Za-z0-9+/=]+)"',
                                                                       block)]


def f32(ext) -> np.ndarray:
    return np.frombuffer(ext.data, dtype="<f4")


def animation(page: str) -> dict:
    """path -> {track name -> (times in seconds, values)} of the page's one Animation."""
    anims = [c for c in commands(page) if c["type"] == "set_animation"]
    assert len(anims) == 1
    out = {}
    for a in anims[0]["animations"]:
        clip = a["clip"]
        out[a["path"]] = {t["name"]: (f32(t["times"]) / clip["fps"],
                                      f32(t["values"]) if hasattr(t["values"], "data")
                                      else np.array(t["values"])) for t in clip["tracks"]}
    return out


# ----------------------------------------------------------------------------- the page


def test_run_writes_a_self_contained_replay_with_one_animation(physics_run):
    page = (physics_run / "replay.html").read_text()
    assert "MeshCat.Viewer" in page and "handle_command_bytearray" in page
    assert not re.search(r"<script[^>]*\ssrc\s*=", page, re.I)  # the viewer is inline
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", page, re.I)
    assert "fetch(" not in page[page.index("var viewer"):]  # commands decode in order
    assert (physics_run / "replay.html").stat().st_size < 3e6
    anim = animation(page)
    assert {"/meshcat/replay/robot1", "/meshcat/replay/robot2"} <= set(anim)
    kinds = {c["type"] for c in commands(page)}
    assert {"set_object", "set_transform", "set_property", "set_animation"} <= kinds


def test_keyframes_follow_the_recorded_poses(physics_run):
    from proactive.viz.replay import HOLD, POSITION_TOLERANCE, load_run

    run = load_run(physics_run)
    anim = animation((physics_run / "replay.html").read_text())
    D, F = run.poses.shape[:2]
    t = (np.arange(D)[:, None] * run.period + np.arange(F)[None] / run.frame_rate).ravel()
    for r, name in enumerate(run.robots):
        times, values = anim[f"/meshcat/replay/{name}"][".position"]
        assert np.all(np.diff(times) > 0)
        assert times[-1] == pytest.approx(D * run.period - 0.2 / run.frame_rate, abs=1e-3)
        xyz = values.reshape(-1, 3)
        got = np.stack([np.interp(t, times, xyz[:, i]) for i in range(2)], axis=1)
        want = run.poses[:, :, r, :2].reshape(-1, 2)
        assert np.abs(got - want).max() <= POSITION_TOLERANCE * run.physics.grid.cell_size + 1e-4
        # the last pose is held until just before the next trajectory starts
        end = np.arange(D) * run.period + run.duration + HOLD / 2
        held = np.stack([np.interp(end, times, xyz[:, i]) for i in range(2)], axis=1)
        assert np.abs(held - run.poses[:, -1, r, :2]).max() < 1e-4


def with_batch_posteriors(src: Path, dst: Path, light_first: bool = True) -> Path:
    """A copy of a run whose posterior.npz holds per-batch arrays; Omega is 0 in batch 1
    and 1 everywhere in the last batch."""
    shutil.copytree(src, dst)
    with np.load(dst / "posterior.npz") as z:
        post = {k: z[k] for k in z.files}
    B = len(json.loads((dst / "summary.json").read_text())["batches"])
    om = np.ones((B,) + post["omega"].shape)
    om[0] = 0.0
    post["omega_batches"] = om
    post["pi_hat_batches"] = np.repeat(post["pi_hat"][None], B, axis=0)
    np.savez_compressed(dst / "posterior.npz", **post)
    (dst / "replay.html").unlink()
    return dst


def test_per_batch_overlays_are_visible_during_their_batch(physics_run, tmp_path):
    from proactive.viz.replay import load_run, write_replay_html

    run_dir = with_batch_posteriors(physics_run, tmp_path / "run")
    page = write_replay_html(run_dir).read_text()
    run = load_run(run_dir)
    anim = animation(page)
    for b in (1, 2):
        for kind in ("policy", "omega"):
            times, vis = anim[f"/meshcat/replay/overlay/{kind}/batch_{b:02d}"][".visible"]
            lo, hi = run.bounds[b - 1] * run.period, run.bounds[b] * run.period
            assert np.allclose(times, [0, lo, hi], atol=1e-3)
            assert vis.tolist() == [b == 1, True, b == 2]
    assert '"per_batch": true' in page


# ----------------------------------------------------------------------------- browser

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium not installed (apt-get install chromium); "
    "the page's script and rendering are not checked")


def screenshot(page: Path, t: float, tmp: Path) -> tuple[np.ndarray, str]:
    """Headless Chromium's 800 x 600 screenshot of page#t=T, and its console log."""
    import imageio.v3 as iio

    png = tmp / f"shot-{t:.2f}.png"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp / 'profile'}",
           "--enable-logging=stderr", "--v=0", f"--screenshot={png}", "--window-size=800,600",
           "--virtual-time-budget=4000", f"{page.resolve().as_uri()}#t={t:.3f}"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert png.exists(), r.stderr[-2000:]
    return iio.imread(png)[..., :3].astype(float) / 255, r.stderr


def script_errors(log: str) -> list[str]:
    return [line for line in log.splitlines() if "CONSOLE" in line
            and re.search(r"Uncaught|TypeError|ReferenceError|SyntaxError|RangeError", line)]


def robot_mask(img: np.ndarray, rgba) -> np.ndarray:
    """Pixels of the robots' shell colour: same hue and saturation (shading scales the
    value only)."""
    from matplotlib.colors import rgb_to_hsv

    hsv, ref = rgb_to_hsv(img), rgb_to_hsv(np.asarray(rgba[:3], float))
    dh = np.abs(hsv[..., 0] - ref[0])
    return (np.minimum(dh, 1 - dh) < 0.02) & (np.abs(hsv[..., 1] - ref[1]) < 0.08) & (
        hsv[..., 2] > 0.3)


def shell_rgba(run, robot: str = "robot2") -> np.ndarray:
    m = run.physics.model
    g = m.geom(f"{robot}/shell").id
    return m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]


@needs_chromium
def test_chromium_shows_the_robots_moving(physics_run, tmp_path):
    from scipy import ndimage

    from proactive.viz.replay import load_run

    run = load_run(physics_run)
    moved = np.linalg.norm(run.poses[:, -1, :, :2] - run.poses[:, 0, :, :2], axis=-1).min(1)
    k = int(np.argmax(moved))  # the trajectory in which both robots travel farthest
    assert moved[k] > 0.9 * run.physics.grid.cell_size
    rgba = shell_rgba(run)
    masks = []
    for t in (k * run.period, k * run.period + run.duration):
        img, log = screenshot(physics_run / "replay.html", t, tmp_path)
        assert not script_errors(log), script_errors(log)
        mask = robot_mask(img, rgba)
        labels, count = ndimage.label(mask)
        sizes = np.bincount(labels.ravel())[1:]
        assert (sizes > 200).sum() >= 1, f"no robot-coloured blob at t={t}"
        masks.append(mask)
        # robot1 has its own colour (blue), so the two robots can be told apart
        blue, _ = ndimage.label(robot_mask(img, shell_rgba(run, "robot1")))
        assert (np.bincount(blue.ravel())[1:] > 200).sum() >= 1, f"no robot1 blob at t={t}"
        assert np.abs(shell_rgba(run, "robot1")[:3] - rgba[:3]).max() > 0.3
    a, b = masks
    iou = (a & b).sum() / (a | b).sum()
    assert iou < 0.3, f"the robots did not move on screen (IoU {iou:.2f})"


@needs_chromium
def test_chromium_switches_the_overlay_with_the_batch(physics_run, tmp_path):
    from proactive.viz.replay import load_run, write_replay_html

    run_dir = with_batch_posteriors(physics_run, tmp_path / "run")
    page = write_replay_html(run_dir)
    run = load_run(run_dir)
    blue = []
    for b in (1, 2):
        img, log = screenshot(page, run.bounds[b - 1] * run.period + 0.1, tmp_path)
        assert not script_errors(log), script_errors(log)
        blue.append(((img[..., 2] - img[..., 0] > 0.25) & (img[..., 2] < 0.75)).mean())
    assert blue[1] > blue[0] + 0.05, blue  # batch 2's Omega (1) is dark blue, batch 1's white


# ----------------------------------------------------------------------------- live


def test_serve_listens_on_localhost_until_interrupted(physics_run):
    proc = subprocess.Popen([sys.executable, "-m", "proactive.cli", "replay", str(physics_run),
                             "--serve"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline, line = time.monotonic() + 60, ""
        while "http://" not in line and time.monotonic() < deadline:
            if select.select([proc.stdout], [], [], 1.0)[0]:
                line = proc.stdout.readline()
            assert proc.poll() is None, proc.stderr.read()
        url = re.search(r"http://\S+", line).group(0)
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    with pytest.raises(OSError):  # the server process is gone
        urllib.request.urlopen(url, timeout=5)


# ----------------------------------------------------------------------------- bad input


@pytest.fixture(scope="module")
def no_poses(physics_run, tmp_path_factory) -> Path:
    """A run folder without poses (like a discrete-backend run's)."""
    dst = tmp_path_factory.mktemp("noposes") / "run"
    shutil.copytree(physics_run, dst)
    with np.load(dst / "trajectories.npz") as z:
        keep = {k: z[k] for k in z.files if k not in ("poses", "frame_rate")}
    np.savez_compressed(dst / "trajectories.npz", **keep)
    (dst / "replay.html").unlink()
    return dst


@pytest.mark.parametrize("command", ["replay", "video"])
@pytest.mark.parametrize("case, key", [("missing", "not a run folder"),
                                       ("empty", "summary.json"), ("no poses", "poses")])
def test_bad_run_folders_exit_2_with_one_line(command, case, key, no_poses, tmp_path):
    folder = {"missing": tmp_path / "nope", "empty": tmp_path, "no poses": no_poses}[case]
    r = proactive(command, folder, env={"MUJOCO_GL": "egl"})
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not (folder / "replay.html").exists() and not (folder / "video.mp4").exists()
