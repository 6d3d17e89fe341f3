"""Viewer benchmarks: streaming rate to a websocket client, and the viewer's cost to the solver.

    python apps/viewer_bench.py                 # both parts, numbers as a markdown table on stdout
    python apps/viewer_bench.py --stream 100000 1000000 --seconds 6
    python apps/viewer_bench.py --slowdown periodic_box:dim=2,n=100

Streaming: a synthetic float32 point cloud of N points (new positions and colours every frame, colours
through the viewer's own colour-map path) pushed as fast as possible; a websocket client in another
process (as a browser would be) counts the frames it receives that carry point updates.
Slowdown: steps/s of a bare ``Simulation.run`` versus the same scene in a playing ``ViewerViser`` with
no client and with one connected client (in another process), 30 frames/s cap.
"""

import argparse
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def client_main(port: int, seconds: float) -> None:
    """Count frames with a point update for ``seconds``; print 'frames bytes seconds'."""
    import msgspec
    import viser
    import zstandard
    from websockets.sync.client import connect

    ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
    ws.send(msgspec.msgpack.encode({
        "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, 0.0, 1.0], "fov": 1.3,
        "near": 0.01, "far": 100.0, "image_height": 600, "image_width": 800, "look_at": [0.0, 0.0, 0.0],
        "up_direction": [0.0, 1.0, 0.0]}))
    dz = zstandard.ZstdDecompressor()
    frames = nbytes = 0
    start = None
    while True:
        try:
            raw = ws.recv(timeout=1.0)
        except TimeoutError:
            if start is not None and time.perf_counter() - start > seconds:
                break
            continue
        n_inner, n_comp = int.from_bytes(raw[0:8], "little"), int.from_bytes(raw[8:16], "little")
        msgs = msgspec.msgpack.decode(dz.decompress(raw[16:16 + n_comp], max_output_size=n_inner))["messages"]
        if any(m.get("type") in ("SceneNodeUpdateMessage", "PointCloudMessage") and m.get("name") == "/particles"
               and "points" in (m.get("updates") or m.get("props") or {}) for m in msgs):
            if start is None:  # start counting at the first cloud (after the backlog)
                start = time.perf_counter()
                continue
            frames += 1
            nbytes += len(raw)
        if start is not None and time.perf_counter() - start > seconds:
            break
    elapsed = time.perf_counter() - start
    ws.close()
    print(frames, nbytes, elapsed, flush=True)


def spawn_client(port: int, seconds: float) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, __file__, "--client", str(port), str(seconds)],
                            stdout=subprocess.PIPE, text=True)


def stream(n: int, seconds: float) -> dict:
    import viser

    from warp_csph.viewer import _lut, colorize

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    rng = np.random.default_rng(0)
    base = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    vals = rng.uniform(0, 1, n)
    lut = _lut("viridis")
    cloud = server.scene.add_point_cloud("/particles", base, colorize(vals, 0, 1, lut), point_size=0.01,
                                         precision="float32", point_shading="flat")
    stop = threading.Event()
    pushed = [0]

    def pusher():
        k = 0
        while not stop.is_set():
            k += 1
            pts = base + np.float32(1e-3 * k)  # a new array each frame, as a live run makes
            cols = colorize(vals + 1e-3 * k, 0, 1, lut)
            with server.atomic():
                cloud.points = pts
                cloud.colors = cols
            pushed[0] += 1

    th = threading.Thread(target=pusher, daemon=True)
    th.start()
    proc = spawn_client(server.get_port(), seconds)
    out = proc.communicate(timeout=seconds + 120)[0].split()
    stop.set()
    th.join()
    server.stop()
    frames, nbytes, elapsed = int(out[0]), int(out[1]), float(out[2])
    return {"points": n, "frames_per_s": frames / elapsed, "points_per_s": frames * n / elapsed,
            "MB_per_s": nbytes / elapsed / 1e6, "pushed_per_s": pushed[0] / elapsed}


def slowdown(spec: str, seconds: float) -> dict:
    from warp_csph import Simulation, scenes
    from warp_csph.viewer import ViewerViser

    name, _, rest = spec.partition(":")
    overrides = scenes.parse_overrides(scenes.get(name).params, [kv for kv in rest.split(",") if kv])
    entry = scenes.get(name)
    params = scenes.make_params(entry, overrides)
    scene = entry.build(params)
    sim = Simulation(scene, device="cpu")
    sim.run(steps=5)  # compile / warm up
    t0, k0 = time.perf_counter(), sim.step_count
    while time.perf_counter() - t0 < seconds:
        sim.run(steps=10)
    bare = (sim.step_count - k0) / (time.perf_counter() - t0)

    def viewer_rate(with_client: bool) -> tuple:
        v = ViewerViser(Simulation(scene, device="cpu"), port=0, verbose=False, fps=30.0).start()
        try:
            time.sleep(1.0)
            proc = spawn_client(v.port, seconds) if with_client else None
            time.sleep(0.5)
            k, t = v.sim.step_count, time.perf_counter()
            time.sleep(seconds)
            rate = (v.sim.step_count - k) / (time.perf_counter() - t)
            fps = None
            if proc is not None:
                out = proc.communicate(timeout=seconds + 60)[0].split()
                fps = int(out[0]) / float(out[2])
            return rate, fps
        finally:
            v.stop()

    alone, _ = viewer_rate(False)
    client, fps = viewer_rate(True)
    return {"scene": spec, "particles": sim.n_particles, "bare_steps_per_s": bare, "viewer_steps_per_s": alone,
            "viewer_client_steps_per_s": client, "client_frames_per_s": fps}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--client", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--stream", type=int, nargs="*", default=[100_000, 1_000_000])
    ap.add_argument("--slowdown", nargs="*", default=["periodic_box:dim=2,n=100,t_end=1e9",
                                                       "periodic_box:dim=2,n=300,t_end=1e9"])
    ap.add_argument("--seconds", type=float, default=6.0)
    a = ap.parse_args()
    if a.client:
        client_main(int(a.client[0]), float(a.client[1]))
        return
    from warp_csph.logging_setup import quiet_warp

    quiet_warp()
    print("| points | frames/s delivered | points/s | MB/s on the wire | frames/s pushed |")
    print("|---:|---:|---:|---:|---:|")
    for n in a.stream:
        r = stream(n, a.seconds)
        print(f"| {n:,} | {r['frames_per_s']:.1f} | {r['points_per_s']:.3g} | {r['MB_per_s']:.0f} | "
              f"{r['pushed_per_s']:.1f} |", flush=True)
    print()
    print("| scene | particles | bare steps/s | viewer, no client | viewer + 1 client | client frames/s |")
    print("|---|---:|---:|---:|---:|---:|")
    for spec in a.slowdown:
        r = slowdown(spec, a.seconds)
        b = r["bare_steps_per_s"]
        print(f"| {r['scene']} | {r['particles']:,} | {b:.1f} | {r['viewer_steps_per_s']:.1f} "
              f"({r['viewer_steps_per_s'] / b:.0%}) | {r['viewer_client_steps_per_s']:.1f} "
              f"({r['viewer_client_steps_per_s'] / b:.0%}) | {r['client_frames_per_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
