"""The self-contained replay page: the scene's commands recorded in-process and inlined
with MeshCat's viewer script."""

from __future__ import annotations

import base64
import html
import json
import os
from pathlib import Path

from proactive.atomic import atomic_path
from proactive.viz.replay.run import Run, _meshcat, load_run
from proactive.viz.replay.scene import build_scene


class _Recorder:
    """A stand-in for meshcat's ViewerWindow that keeps the packed commands in order,
    so a scene can be written as a static page without starting a server."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower(), force_float_precision="single"))


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#replay-caption {{ position: fixed; left: 8px; top: 8px; max-width: 46em; padding: 6px 9px;
  font: 13px/1.35 sans-serif; color: #111; background: rgba(255, 255, 255, 0.82);
  border-radius: 4px; pointer-events: none; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="replay-caption"></div>
<script>
{viewer}
</script>
<script type="application/json" id="replay-info">{info}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var bin = atob(commands[i]), bytes = new Uint8Array(bin.length);
    for (var j = 0; j < bin.length; j++) bytes[j] = bin.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
}})();
</script>
<script>
(function () {{
  var info = JSON.parse(document.getElementById("replay-info").textContent);
  var caption = document.getElementById("replay-caption");
  var anim = viewer.animator;
  function seekHash() {{
    var m = /(?:^#|[#&])t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!m) return;
    var t = parseFloat(m[1]);
    if (!isFinite(t)) return;
    anim.pause();
    anim.seek(t);
    anim.display_progress(t);
  }}
  function now() {{
    return anim.actions.reduce(function (acc, a) {{ return Math.max(acc, a.time); }}, 0);
  }}
  function fmt(x, d) {{ return (x === null || x === undefined) ? "-" : Number(x).toFixed(d); }}
  function describe(t) {{
    var k = Math.min(info.trajectories - 1, Math.max(0, Math.floor(t / info.period)));
    var b = 0;
    while (b + 1 < info.bounds.length - 1 && k >= info.bounds[b + 1]) b++;
    var bt = info.batches[b] || {{}};
    var s = "<b>" + info.scenario + "</b> &middot; batch " + (b + 1) + "/" +
      (info.bounds.length - 1) + " &middot; trajectory " + (k + 1) + "/" + info.trajectories +
      " &middot; t = " + t.toFixed(1) + " s";
    if (info.robots && info.robots.length === 2)
      s += " &middot; <span style='color:#2673f2'>&#9679; robot1</span> " +
        "<span style='color:#f28c1a'>&#9679; robot2</span>";
    var move = Math.floor((t - k * info.period) / info.move_time);
    if (info.collision_step[k] >= 0 && move >= info.collision_step[k])
      s += " &middot; <b>collision</b> in move " + (info.collision_step[k] + 1);
    s += "<br>batch L1 " + fmt(bt.l1, 2) + ", error fraction " + fmt(bt.error_fraction, 3);
    if (bt.goal_reached !== null && bt.goal_reached !== undefined)
      s += ", goal reached " + bt.goal_reached + ", collisions " + bt.collisions;
    if (bt.value !== null && bt.value !== undefined)
      s += "<br>robot1's plan: value " + fmt(bt.value, 3) + " of the oracle's " +
        fmt(bt.oracle_value, 3) + (bt.explored ? " (an exploring batch)" : "");
    var ov = info.overlay;
    if (ov) {{
      s += "<br>arrows: robot2's inferred policy" + (ov.robot1_cell === null ? "" :
        " given robot1 at cell " + ov.robot1_cell + " (outlined)") +
        "; blue: &Omega; summed over actions" + (ov.robot1_cell === null ? "" :
        ", mean over robot1's cell") + " (darkest = " + ov.omega_max.toFixed(2) + ")" +
        (ov.per_batch ? "; per batch" : "; final posterior (per-batch posteriors not recorded)");
    }}
    return s;
  }}
  var last = null;
  function tick() {{
    var s = describe(now());
    if (s !== last) {{ caption.innerHTML = s; last = s; }}
    window.requestAnimationFrame(tick);
  }}
  seekHash();
  window.addEventListener("hashchange", seekHash);
  tick();
}})();
</script>
</body>
</html>
"""


def _viewer_js() -> str:
    meshcat = _meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")


def replay_html(run: Run) -> str:
    """The replay page of a loaded run, as text."""
    meshcat = _meshcat()

    rec = _Recorder()
    info = build_scene(meshcat.Visualizer(window=rec), run)
    cmds = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in rec.commands)
    return _PAGE.format(title=html.escape(f"replay: {run.scenario.name}"), viewer=_viewer_js(),
                        info=json.dumps(info).replace("</", "<\\/"), commands=cmds)


def write_replay_html(run_dir: str | os.PathLike, html_path: str | os.PathLike | None = None
                      ) -> Path:
    """Write the self-contained replay page of a physics run folder (default
    RUN_DIR/replay.html); bad input raises ScenarioError.  Returns the file's path."""
    run = load_run(run_dir)
    out = Path(html_path) if html_path is not None else run.folder / "replay.html"
    text = replay_html(run)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return out
