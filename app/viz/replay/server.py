"""The replay served live: a MeshCat server on 127.0.0.1 (a child process) until Ctrl-C."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import time

from proactive.viz.replay.run import _meshcat, load_run
from proactive.viz.replay.scene import build_scene


def _bridge_main() -> None:
    """A MeshCat server whose web server, like its ZMQ socket, listens on 127.0.0.1 only
    (meshcat's own server listens on every interface)."""
    _meshcat()
    import tornado.web
    from meshcat.servers import zmqserver as zs

    class LocalApp(tornado.web.Application):
        def listen(self, port, address="127.0.0.1", **kwargs):
            return super().listen(port, address="127.0.0.1", **kwargs)

    class LocalBridge(zs.ZMQWebSocketBridge):
        def make_app(self):
            return LocalApp([
                (r"/static/(.*)", zs.StaticFileHandlerNoCache,
                 {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML}),
                (r"/", zs.WebSocketHandler, {"bridge": self})])

    bridge = LocalBridge(host="127.0.0.1")
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


def _start_server() -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-u", "-m", "proactive.viz.replay.server",
                             "--meshcat-server"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    zmq_url = None
    deadline = time.monotonic() + 30
    while zmq_url is None:
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if line.startswith("zmq_url="):
            zmq_url = line.split("=", 1)[1]
        elif proc.poll() is not None or time.monotonic() > deadline:
            _stop(proc)
            raise RuntimeError("the MeshCat server did not start")
    proc.stdout.readline()  # web_url=...
    return proc, zmq_url


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server process (Visualizer.close() is broken in meshcat 0.3.2)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout:
        proc.stdout.close()


def serve_replay(run_dir: str | os.PathLike, *, ready=None) -> None:
    """Show a run's replay live in MeshCat on 127.0.0.1: prints the URL and blocks until
    Ctrl-C, then stops the server.  ``ready(url)``, if given, is called once the scene is
    loaded instead of blocking (tests)."""
    meshcat = _meshcat()
    from meshcat.visualizer import ViewerWindow

    run = load_run(run_dir)
    proc, zmq_url = _start_server()
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL; we do below
            window = ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])
        vis = meshcat.Visualizer(window=window)
        build_scene(vis, run)
        url = window.web_url
        if ready is not None:
            print(f"replay of {run.folder} at {url} (Ctrl-C to stop)", flush=True)
            ready(url)
            return

        def interrupt(signum, frame):
            raise KeyboardInterrupt

        # Ctrl-C and kill PID stop it cleanly, also where SIGINT came in ignored (a
        # background job of a shell ignores it, and Python then never raises
        # KeyboardInterrupt); set before the URL is printed, so no signal is missed
        previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            print(f"replay of {run.folder} at {url} (Ctrl-C to stop)", flush=True)
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    finally:
        _stop(proc)


if __name__ == "__main__":
    if sys.argv[1:] == ["--meshcat-server"]:
        _bridge_main()
