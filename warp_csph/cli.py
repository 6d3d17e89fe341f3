"""Command line: ``warp-csph scenes`` and ``warp-csph run SCENE [--set key=value ...]``.

``run`` shows a progress bar on a TTY and, with ``--json``, prints one JSON object (scene, parameters,
solver, particles, steps, wall_s, device, precision, errors) as its last stdout line.
"""

import argparse
import json
import math
import sys


def _default_device() -> str:
    import warp as wp

    wp.init()
    return "cuda" if wp.is_cuda_available() else "cpu"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="warp-csph", description="Contact SPH (CSPH) on NVIDIA Warp")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("scenes", help="list the scenes")
    run = sub.add_parser("run", help="run a scene headless")
    run.add_argument("scene")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="scene parameter (repeatable); see 'warp-csph scenes --params'")
    run.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: cuda if present, else cpu)")
    run.add_argument("--precision", choices=("f32", "f64"), default="f64")
    run.add_argument("--kernel", choices=("cubic", "wendland"), default="cubic")
    run.add_argument("--scheme", choices=("csph", "muscl"), default="csph")
    run.add_argument("--limiter", choices=("minmod", "vanleer", "mc"), default="minmod")
    run.add_argument("--continuity", choices=("contact", "average"), default=None,
                     help="velocity in the continuity equation (M3): contact U* or pair average")
    run.add_argument("--alpha", type=float, default=None, help="h_ij = alpha (D_i + D_j)")
    run.add_argument("--cfl", type=float, default=None)
    run.add_argument("--impedance-slope", type=float, default=None)
    run.add_argument("--t-end", type=float, default=None, help="end time [s] (default: the scene's)")
    run.add_argument("--out", default=None, help="write frames to this VTKHDF file (.vtkhdf / .hdf)")
    run.add_argument("--output-interval", type=float, default=None, help="time between frames [s] (default: end/20)")
    run.add_argument("--json", action="store_true", help="print a JSON summary as the last stdout line")
    from . import calibration, verify

    verify.add_cli(sub)
    calibration.add_cli(sub)
    for optional in ("viewer", "bench"):
        try:
            module = __import__(f"warp_csph.{optional}", fromlist=["add_cli"])
        except ImportError:  # the viewer needs viser (the [viewer] extra)
            continue
        module.add_cli(sub)
    sc = sub.choices["scenes"]
    sc.add_argument("--params", action="store_true", help="also list each scene's parameters and defaults")
    return ap


def cmd_scenes(args) -> int:
    import dataclasses

    from . import scenes

    for name in scenes.names():
        entry = scenes.get(name)
        print(f"{name:16s} {entry.description}")
        if args.params:
            for f in dataclasses.fields(entry.params):
                print(f"    {f.name} = {f.default!r}")
    return 0


def cmd_run(args) -> int:
    import time

    import warp as wp

    from . import scenes
    from .config import SolverConfig
    from .simulation import Simulation
    from .solver import NonFiniteError

    entry = scenes.get(args.scene)
    params = scenes.make_params(entry, scenes.parse_overrides(entry.params, args.overrides))
    scene = entry.build(params)
    opts = {"precision": args.precision, "kernel": args.kernel, "scheme": args.scheme, "limiter": args.limiter}
    for name in ("continuity", "alpha", "cfl", "impedance_slope"):
        if getattr(args, name) is not None:
            opts[name] = getattr(args, name)
    config = SolverConfig(**opts)
    device = args.device or _default_device()
    sim = Simulation(scene, config, device=device)
    t_end = args.t_end if args.t_end is not None else scene.end_time
    if args.out:
        sim.open_output(args.out)
    interval = args.output_interval if args.output_interval is not None else (t_end / 20 if t_end > 0 else None)
    start = time.perf_counter()
    status = "ok"
    try:
        sim.run(t_end=t_end, output_interval=interval if args.out else None, progress=sys.stderr.isatty())
    except NonFiniteError as err:
        status = f"non-finite: {err}"
        print(f"error: {err}", file=sys.stderr)
    finally:
        sim.close_output()
    total = time.perf_counter() - start
    errors = entry.errors(sim, params) if (entry.errors and status == "ok") else {}
    summary = {"scene": args.scene, "parameters": scene.params, "solver": config.to_dict(),
               "particles": sim.n_particles, "steps": sim.step_count, "t": sim.t, "wall_s": total,
               "step_wall_s": sim.wall_s, "device": str(sim.device), "precision": config.precision,
               "mean_neighbors": sim.mean_neighbors, "errors": errors, "status": status, "output": args.out}
    if not args.json:
        print(f"{args.scene}: {sim.n_particles} particles, {sim.step_count} steps to t = {sim.t:.6g} s "
              f"in {total:.2f} s on {sim.device} ({config.precision})")
        for k, v in errors.items():
            print(f"  {k} = {v:.6g}")
        if args.out:
            print(f"  frames written to {args.out}")
    else:
        print(json.dumps(summary, default=lambda o: None if isinstance(o, float) and not math.isfinite(o) else str(o)))
    return 0 if status == "ok" else 3


def main(argv=None) -> int:
    from .logging_setup import quiet_warp

    quiet_warp()
    args = _parser().parse_args(argv)
    try:
        if args.command == "scenes":
            return cmd_scenes(args)
        if args.command == "run":
            return cmd_run(args)
        return args.func(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
