"""Command line: ``warp-csph scenes`` and ``warp-csph run SCENE [--set key=value ...]``.

``run`` shows a progress bar on a TTY and, with ``--json``, prints one JSON object (scene, parameters,
solver, particles, steps, wall_s, device, precision, errors, conservation drift, checkpoints) as its last
stdout line. ``run SCENE --checkpoint-every N [--checkpoint PATH]`` writes restart files;
``run --restart FILE [--until T] [--out PATH]`` continues one. Files the user did not name (default
checkpoint paths, ``<out>.restart.h5``) are never overwritten without ``--force``.
"""

import argparse
import json
import math
import sys
from pathlib import Path


def _default_device() -> str:
    import warp as wp

    wp.init()
    return "cuda" if wp.is_cuda_available() else "cpu"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="warp-csph", description="Contact SPH (CSPH) on NVIDIA Warp")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("scenes", help="list the scenes")
    run = sub.add_parser("run", help="run a scene headless")
    run.add_argument("scene", nargs="?", default=None, help="scene name (or --restart FILE)")
    run.add_argument("--restart", default=None, metavar="FILE",
                     help="continue the run saved in this checkpoint (its scene, solver options and device)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="scene parameter (repeatable); see 'warp-csph scenes --params'")
    run.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: cuda if present, else cpu)")
    run.add_argument("--precision", choices=("f32", "f64"), default=None, help="(default f64)")
    run.add_argument("--kernel", choices=("cubic", "wendland"), default=None, help="(default cubic)")
    run.add_argument("--scheme", choices=("csph", "muscl"), default=None, help="(default csph)")
    run.add_argument("--limiter", choices=("minmod", "vanleer", "mc"), default=None, help="(default minmod)")
    run.add_argument("--continuity", choices=("contact", "average", "normalised"), default=None,
                     help="velocity in the continuity equation (M3): contact U*, pair average, or U* with L^-1 "
                          "(fluids without bodies)")
    run.add_argument("--alpha", type=float, default=None, help="h_ij = alpha (D_i + D_j)")
    run.add_argument("--cfl", type=float, default=None)
    run.add_argument("--impedance-slope", type=float, default=None)
    run.add_argument("--integrator", choices=("heun", "leapfrog"), default=None,
                     help="time integrator (default heun; leapfrog: one evaluation per step)")
    run.add_argument("--t-end", "--until", dest="t_end", type=float, default=None,
                     help="end time [s] (default: the scene's; on --restart the saved run's)")
    run.add_argument("--out", default=None, help="write frames to this VTKHDF file (.vtkhdf / .hdf)")
    run.add_argument("--output-interval", type=float, default=None,
                     help="time between frames [s] (default: end/20; on --restart the saved run's)")
    run.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                     help="write a checkpoint every N steps and at the end (0: only at the end)")
    run.add_argument("--checkpoint", default=None, metavar="PATH",
                     help="checkpoint file ({step} is replaced by the step count; default <out>.checkpoint.h5, "
                          "else <scene>.checkpoint.h5)")
    run.add_argument("--min-dt-fraction", type=float, default=1e-6,
                     help="stop when dt falls below this fraction of the first step's (0: never)")
    run.add_argument("--force", action="store_true",
                     help="overwrite existing files the run derives names for (default checkpoint, <out>.restart.h5)")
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


_SOLVER_OPTIONS = ("precision", "kernel", "scheme", "limiter", "continuity", "alpha", "cfl", "impedance_slope",
                   "integrator")


def _check_paths(args, checkpoint_path, scene_name):
    """Refuse to overwrite files the user did not name, and outputs that would clobber an input."""
    from pathlib import Path

    def same(a, b):
        return a is not None and b is not None and Path(a).resolve() == Path(b).resolve()

    if args.out and same(args.out, args.restart):
        raise ValueError(f"--out {args.out} is the restart file being read")
    if args.out and same(args.out, checkpoint_path):
        raise ValueError(f"--out and the checkpoint path are the same file ({args.out})")
    if checkpoint_path is None:
        return
    derived = [] if args.checkpoint else [checkpoint_path]
    if "{step" not in str(checkpoint_path):
        p = Path(str(args.out) + ".restart.h5") if args.out else None
        if p is None:
            c = Path(checkpoint_path)
            p = c.with_name((c.name[:-3] if c.name.endswith(".h5") else c.name) + ".restart.h5")
        derived.append(str(p))
    for path in derived:
        if Path(path).exists() and not args.force:
            raise ValueError(f"{path} exists and was not named on the command line; refusing to overwrite it "
                             f"(name it with --checkpoint, or pass --force)")


def cmd_run(args) -> int:
    import time

    from . import scenes
    from .config import SolverConfig
    from .simulation import DtCollapseError, Simulation
    from .solver import DomainExitError, NonFiniteError, RunawayError

    if args.restart and args.scene:
        raise ValueError(f"give a scene or --restart FILE, not both (got scene {args.scene!r} and --restart)")
    if not args.restart and not args.scene:
        raise ValueError("run needs a scene name or --restart FILE")
    if args.checkpoint_every is not None and args.checkpoint_every < 0:
        raise ValueError(f"--checkpoint-every must be >= 0, got {args.checkpoint_every}")
    if args.output_interval is not None and not (args.output_interval > 0.0 and math.isfinite(args.output_interval)):
        raise ValueError(f"--output-interval must be finite and > 0 [s], got {args.output_interval!r}")
    for flag, path in (("--out", args.out), ("--checkpoint", args.checkpoint)):
        if path and "{step" not in str(path) and not Path(path).resolve().parent.is_dir():
            raise ValueError(f"{flag} {path}: the directory {Path(path).resolve().parent} does not exist")
    from . import distributed

    comm = distributed.world()  # None unless launched by mpirun with more than one rank (and mpi4py present)
    if comm is not None and comm.Get_rank() == 0:
        import logging

        logging.basicConfig(format="%(message)s")
        logging.getLogger(distributed.__name__).setLevel(logging.INFO)  # the per-frame load-balance report
    if args.restart:
        from .checkpoint import load_checkpoint

        changed = [f"--{name.replace('_', '-')}" for name in _SOLVER_OPTIONS if getattr(args, name) is not None]
        if args.overrides:
            changed.insert(0, "--set")
        if changed:
            raise ValueError(f"--restart continues the saved scene and solver configuration; "
                             f"{', '.join(changed)} cannot be changed on restart")
        sim = load_checkpoint(args.restart, device=distributed.rank_device(comm, args.device) if comm else args.device)
        scene, config = sim.scene, sim.config
        entry = scenes.get(scene.name)
        params = entry.params(**scene.params)
        t_end = args.t_end if args.t_end is not None else (sim.run_t_end if sim.run_t_end is not None else scene.end_time)
        if not t_end >= sim.t:
            raise ValueError(f"--until {t_end!r} is before the checkpoint's time t = {sim.t!r}")
        saved_interval = sim.frame_interval
        interval = args.output_interval if args.output_interval is not None else saved_interval
        land = interval is not None and interval == saved_interval
        scene_name = scene.name
    else:
        entry = scenes.get(args.scene)
        params = scenes.make_params(entry, scenes.parse_overrides(entry.params, args.overrides))
        scene = entry.build(params)
        opts = {"precision": args.precision or "f64", "kernel": args.kernel or "cubic",
                "scheme": args.scheme or "csph", "limiter": args.limiter or "minmod"}
        for name in ("continuity", "alpha", "cfl", "impedance_slope", "integrator"):
            if getattr(args, name) is not None:
                opts[name] = getattr(args, name)
        config = SolverConfig(**opts)
        sim = None
        t_end = args.t_end if args.t_end is not None else scene.end_time
        interval = args.output_interval
        land = False
        scene_name = args.scene
    if interval is None and args.out:
        interval = t_end / 20 if t_end > 0 else None
    checkpoint_path = None
    if args.checkpoint_every is not None or args.checkpoint:
        checkpoint_path = args.checkpoint or (f"{args.out}.checkpoint.h5" if args.out else f"{scene_name}.checkpoint.h5")
    _check_paths(args, checkpoint_path, scene_name)
    if sim is None:
        device = distributed.rank_device(comm, args.device) if comm else (args.device or _default_device())
        sim = Simulation(scene, config, device=device)
    sim = distributed.maybe_distribute(sim, comm)
    root = getattr(sim, "is_root", True)  # under MPI only rank 0 prints
    restarted_from = args.restart
    if args.out:
        sim.open_output(args.out, attrs={"restarted_from": str(restarted_from)} if restarted_from else None)
    start = time.perf_counter()
    status = "ok"
    failure_checkpoint = None
    try:
        sim.run(t_end=t_end, output_interval=interval if (args.out or land) else None, land_on_frames=land,
                progress=sys.stderr.isatty(), min_dt_fraction=args.min_dt_fraction,
                checkpoint_every=(args.checkpoint_every if args.checkpoint_every is not None else 0)
                if checkpoint_path else None, checkpoint_path=checkpoint_path)
    except (NonFiniteError, DtCollapseError) as err:
        kind = ("dt-collapse" if isinstance(err, DtCollapseError) else
                "domain-exit" if isinstance(err, DomainExitError) else
                "runaway" if isinstance(err, RunawayError) else "non-finite")
        status = f"{kind}: {err}"
        failure_checkpoint = getattr(err, "checkpoint", None)
        if root:
            print(f"error: {err}", file=sys.stderr)
        if failure_checkpoint and root:
            print(f"last good state (t = {sim.t:.6g} s) written to {failure_checkpoint}", file=sys.stderr)
    finally:
        sim.close_output()
    total = time.perf_counter() - start
    errors = entry.errors(sim, params) if (entry.errors and status == "ok") else {}
    cons = sim.conservation()
    summary = {"scene": scene_name, "parameters": scene.params, "solver": config.to_dict(),
               "particles": sim.n_particles, "steps": sim.step_count, "t": sim.t, "wall_s": total,
               "step_wall_s": sim.wall_s, "device": str(sim.device), "precision": config.precision,
               "mean_neighbors": sim.mean_neighbors, "errors": errors, "status": status, "output": args.out,
               "conservation": {"drift": cons["drift"], "start": cons["start"], "end": cons["now"]},
               "checkpoint": str(sim.last_checkpoint) if sim.last_checkpoint else None,
               "failure_checkpoint": str(failure_checkpoint) if failure_checkpoint else None,
               "restarted_from": restarted_from}
    if hasattr(sim, "balance_summary"):
        summary["mpi"] = sim.balance_summary()  # ranks, slabs, per-frame particles and compute seconds per rank
    if not root:
        pass
    elif not args.json:
        how = f"restarted from {restarted_from}, " if restarted_from else ""
        print(f"{scene_name}: {sim.n_particles} particles, {how}{sim.step_count} steps to t = {sim.t:.6g} s "
              f"in {total:.2f} s on {sim.device} ({config.precision})")
        for k, v in errors.items():
            print(f"  {k} = {v:.6g}")
        d = cons["drift"]
        print(f"  drift: mass {d['mass']:.3g}, momentum {d['momentum']:.3g}, angular momentum "
              f"{d['angular_momentum']:.3g}, energy {d['energy']:.3g}")
        if args.out:
            print(f"  frames written to {args.out}")
        if sim.last_checkpoint:
            print(f"  checkpoint written to {sim.last_checkpoint}")
    else:
        def default(o):
            if hasattr(o, "tolist"):
                return o.tolist()
            return None if isinstance(o, float) and not math.isfinite(o) else str(o)

        print(json.dumps(summary, default=default))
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
