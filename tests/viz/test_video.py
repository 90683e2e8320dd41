"""Videos (docs/architecture.md §8): MuJoCo's offscreen renderer replays a physics run's poses into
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


def _run_like(batches: int, trajectories: int, length: int, per_move: int = 20):
    """What select_frames reads of a run: its batches' bounds, poses, loop length."""
    from types import SimpleNamespace

    F = length * per_move + 1
    return SimpleNamespace(folder="run", bounds=np.arange(batches + 1) * trajectories,
                           poses=np.zeros((batches * trajectories, F, 2, 3)),
                           scenario=SimpleNamespace(loop=SimpleNamespace(length=length)))


def test_the_default_video_is_the_last_batch_within_the_frame_budget():
    from proactive.viz.video import FRAME_BUDGET, select_frames

    demo = _run_like(30, 5, 12)  # make demo's physics run: 150 trajectories of 241 frames
    pick = select_frames(demo)
    assert pick.trajs.tolist() == list(range(145, 150)) and pick.stride == 4
    assert pick.frames(241) <= FRAME_BUDGET < select_frames(demo, stride=3).frames(241)
    assert pick.what == "batch 30/30, 5 trajectories, every 4th frame"
    # all batches: every trajectory, the stride at most a quarter of a move's 20 frames
    every = select_frames(demo, "all")
    assert len(every.trajs) == 150 and every.stride == 5
    assert every.what == "batches 1-30/30, 150 trajectories, every 5th frame"
    assert select_frames(demo, [2, 7], 1).what == "2 of 30 batches, 10 trajectories, every frame"
    # a small run renders every frame
    assert select_frames(_run_like(2, 2, 3)).stride == 1


def test_a_huge_last_batch_is_previewed_by_its_first_trajectories():
    from proactive.viz.video import FRAME_BUDGET, select_frames

    pick = select_frames(_run_like(1, 5000, 10))  # the defaults: 5000 trajectories of 10 steps
    assert pick.stride == 5 and pick.trajs.tolist() == list(range(9))
    assert pick.frames(201) <= FRAME_BUDGET
    assert pick.what == "batch 1/1, trajectories 1-9 of 5000, every 5th frame"
    assert len(select_frames(_run_like(1, 5000, 10), "all").trajs) == 5000


@pytest.mark.parametrize("batches, stride, key", [("first", "auto", "batches"),
                                                  ([0], "auto", "batches"),
                                                  ("last", "fast", "stride"),
                                                  ("last", 0, "stride")])
def test_bad_selections_are_one_line(batches, stride, key):
    from proactive.config import ScenarioError
    from proactive.viz.video import select_frames

    with pytest.raises(ScenarioError) as info:
        select_frames(_run_like(2, 2, 3), batches, stride)
    assert info.value.key == key and "\n" not in str(info.value)


def test_the_progress_bar_names_what_is_rendered(gl, physics_run, tmp_path):
    import imageio.v2 as imageio

    with np.load(physics_run / "trajectories.npz") as z:
        F = z["poses"].shape[1]
    out = tmp_path / "d.mp4"
    r = proactive("video", physics_run, "--out", out, "--width", "160", "--height", "128",
                  env=EGL)
    assert r.returncode == 0, r.stderr
    assert "video: batch 2/2, 2 trajectories, every frame" in r.stderr
    reader = imageio.get_reader(out)
    try:
        assert reader.count_frames() == 2 * F  # the last batch's two trajectories
    finally:
        reader.close()
    r = proactive("video", physics_run, "--out", out, "--width", "160", "--height", "128",
                  "--batches", "all", "--stride", "2", env=EGL)
    assert r.returncode == 0 and "video: batches 1-2/2, 4 trajectories, every 2nd frame" \
        in r.stderr, r.stderr
