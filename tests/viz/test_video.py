"""Videos (DESIGN.md §8): MuJoCo's offscreen renderer replays a physics run's poses into
an MP4 that reads back with one frame per recorded pose; no GL and bad input exit 2."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import offscreen_problem, proactive
from tests.viz.test_replay import make_physics_run

EGL = {"MUJOCO_GL": "egl"}  # the CLI sets it too; explicit, as pytest's process may differ


@pytest.fixture(scope="module")
def gl():
    why = offscreen_problem()
    if why is not None:
        pytest.skip(f"no offscreen OpenGL here: {why}")


@pytest.fixture(scope="module")
def physics_run(tmp_path_factory):
    return make_physics_run(tmp_path_factory.mktemp("video"))


def test_video_has_one_frame_per_recorded_pose(gl, physics_run, tmp_path):
    import imageio.v2 as imageio

    with np.load(physics_run / "trajectories.npz") as z:
        D1, F = 2, z["poses"].shape[1]  # batch 1 holds the first 2 trajectories
        rate = float(z["frame_rate"])
    out = tmp_path / "v.mp4"
    r = proactive("video", physics_run, "--out", out, "--width", "160", "--height", "128",
                  "--batches", "1", "--quiet", env=EGL)
    assert r.returncode == 0, r.stderr
    reader = imageio.get_reader(out)
    try:
        assert reader.count_frames() == D1 * F
        meta = reader.get_meta_data()
        assert meta["fps"] == pytest.approx(rate) and tuple(meta["size"]) == (160, 128)
        frame = reader.get_data(0)
    finally:
        reader.close()
    assert frame.shape == (128, 160, 3) and frame.std() > 10  # a picture, not a blank
    assert not list(tmp_path.glob(".*tmp*"))  # written under a temporary name, renamed


def test_stride_renders_every_kth_frame_in_real_time(gl, physics_run, tmp_path):
    import imageio.v2 as imageio

    with np.load(physics_run / "trajectories.npz") as z:
        n, rate = 2 * z["poses"].shape[1], float(z["frame_rate"])
    out = tmp_path / "s.mp4"
    r = proactive("video", physics_run, "--out", out, "--width", "160", "--height", "128",
                  "--batches", "1", "--stride", "4", "--quiet", env=EGL)
    assert r.returncode == 0, r.stderr
    reader = imageio.get_reader(out)
    try:
        assert reader.count_frames() == len(range(0, n, 4))
        assert reader.get_meta_data()["fps"] == pytest.approx(rate / 4)
    finally:
        reader.close()


@pytest.mark.parametrize("args, key", [(["--width", "100"], "--width"),
                                       (["--batches", "3"], "--batches"),
                                       (["--stride", "0"], "--stride")])
def test_bad_video_options_exit_2_with_one_line(physics_run, args, key):
    r = proactive("video", physics_run, *args, env=EGL)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr
    assert not (physics_run / "video.mp4").exists()


def test_no_gl_is_one_clear_line(physics_run):
    r = proactive("video", physics_run, env={"MUJOCO_GL": "disable"})
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "MUJOCO_GL" in lines[0] and "Traceback" not in r.stderr
    assert not (physics_run / "video.mp4").exists()


def test_run_video_on_a_discrete_scenario_fails_before_running(tmp_path):
    sc = tmp_path / "d.toml"
    sc.write_text("[floor]\nrows = 3\ncols = 3\n[loop]\ntrajectories = 5\n")
    r = proactive("run", sc, "--out", tmp_path / "run", "--video", "--quiet", env=EGL)
    assert r.returncode == 2 and "loop.backend" in r.stderr, r.stderr
    assert not (tmp_path / "run").exists()


def test_captions_name_batch_trajectory_and_step(physics_run):
    from proactive.viz.replay import load_run
    from proactive.viz.video import caption

    run = load_run(physics_run)
    L, F = run.scenario.loop.length, run.poses.shape[1]
    nb, last = len(run.bounds) - 1, int(run.bounds[-1]) - 1
    per_move = (F - 1) // L
    assert caption(run, 0, 0) == f"batch 1/{nb}  trajectory 1/{run.bounds[1]}  step 1/{L}"
    assert caption(run, 0, per_move - 1).endswith(f"step 1/{L}")
    assert caption(run, 0, per_move).endswith(f"step 2/{L}")
    assert caption(run, 0, F - 1).endswith(f"step {L}/{L}")
    first = int(run.bounds[-2])
    assert caption(run, last, 0).startswith(f"batch {nb}/{nb}  trajectory {last - first + 1}/")


def test_frames_carry_the_caption_band(gl, physics_run, tmp_path):
    """With labels the top band is dark with light text, and changes from step to step;
    without them the frame is the bare render."""
    import imageio.v2 as imageio

    def frames(*extra):
        out = tmp_path / f"v{len(extra)}.mp4"
        r = proactive("video", physics_run, "--out", out, "--width", "320", "--height", "240",
                      "--batches", "1", "--quiet", *extra, env=EGL)
        assert r.returncode == 0, r.stderr
        reader = imageio.get_reader(out)
        try:
            return [reader.get_data(i) for i in range(reader.count_frames())]
        finally:
            reader.close()

    labelled, bare = frames(), frames("--no-labels")
    band = slice(0, 240 // 30 + 4)  # the band's rows (font size height // 30)
    top = labelled[0][band].astype(float)
    assert np.median(top) < 40 and (top > 200).mean() > 0.01  # dark band, light text
    assert not np.allclose(labelled[0][band], bare[0][band], atol=30)
    # the last frame's caption (trajectory 2, the last step) differs from the first's
    assert np.abs(labelled[-1][band].astype(int) - labelled[0][band].astype(int)).max() > 100
    below = slice(240 // 30 + 8, None)
    assert np.abs(labelled[0][below].astype(int) - bare[0][below].astype(int)).mean() < 3
