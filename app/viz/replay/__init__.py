"""Replays of a physics run folder in MeshCat (docs/architecture.md §8).

``write_replay_html`` writes ONE self-contained HTML file: MeshCat's viewer script and
every scene command are inlined, so it opens from disk with no server and no network.
``serve_replay`` shows the same scene live in MeshCat on 127.0.0.1 until Ctrl-C.

The scene comes from the compiled MjModel of the run's floor (``sim.physics.PhysicsFloor``
rebuilt from the run's scenario.toml): every visible geom (groups 0-2, MuJoCo's default)
of type plane, box, cylinder, sphere, capsule or ellipsoid, with its size, colour and the
plane's checker texture.  MuJoCo's sizes are halves and its cylinders run along z; MeshCat
boxes take full lengths and its cylinders run along y, so cylinders get a quarter turn
about x.  The floor is shifted so that its centre is MeshCat's origin (where the orbit
camera looks).

Timeline.  All trajectories of the run play one after another, in the order of
trajectories.npz (batch by batch): trajectory k starts at ``k * (duration + HOLD)``
seconds, holds its last pose for ``HOLD`` seconds, then the robots jump to the next start.
The robots' poses are keyframes of ONE ``meshcat.animation.Animation`` (set once), with
redundant keyframes dropped: a key is kept only where linear interpolation between the
kept keys would be off by more than ``POSITION_TOLERANCE`` cells or ``YAW_TOLERANCE``
radians (Ramer-Douglas-Peucker on time): a 30-batch ch4-multi run (300 trajectories,
60300 frames per robot) keeps about 26000 position and 900 orientation keys per robot, and
its page is about 2 MB, 0.85 MB of which is MeshCat's viewer script.
Tracks are written as typed arrays (three.js's ``times``/``values`` form of a keyframe
track) rather than MeshCat's per-key dictionaries.

Overlays (under ``replay/overlay``, each can be hidden in MeshCat's scene tree):
``policy`` draws robot2's inferred policy as arrows (length ~ probability, a square for
Stay) given robot1 at its start cell (outlined in white; single-robot runs: the policy
itself); ``omega`` is a blue heat map of Omega summed over actions and averaged over
robot1's cell (darker = more uncertain, one colour scale for the whole run).  Per batch
overlays: when posterior.npz holds per-batch arrays ``pi_hat_batches`` (B, S, 5) and
``omega_batches`` (B, S, 5), there is one overlay per batch and a boolean ``visible``
track in the same Animation shows batch b's overlay exactly while batch b's trajectories
play.  Run folders that hold only the final posterior (``pi_hat``, ``omega``) get one
overlay, labelled "final posterior", shown throughout.

MeshCat's ``Visualizer.static_html()`` asks a running server for its scene; here the
commands are recorded in-process (``_Recorder``, no server, no port) and written into the
page that server would write (its viewer script inline), except that they are decoded
synchronously, in order (the server's page fetch()es data: URLs, which may resolve late).

The page adds a caption (batch, trajectory, time, the batch's metrics) and accepts a URL
hash ``#t=SECONDS`` that pauses the animation at that time (``replay.html#t=12.5``).
"""

from proactive.viz.replay.keyframes import POSITION_TOLERANCE, YAW_TOLERANCE, simplify
from proactive.viz.replay.page import replay_html, write_replay_html
from proactive.viz.replay.run import HOLD, Run, load_run
from proactive.viz.replay.scene import build_scene
from proactive.viz.replay.server import serve_replay

__all__ = ["HOLD", "POSITION_TOLERANCE", "YAW_TOLERANCE", "Run", "build_scene", "load_run",
           "replay_html", "serve_replay", "simplify", "write_replay_html"]
