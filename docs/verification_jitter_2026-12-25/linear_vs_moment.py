"""The verify cases with MUSCL's gradient normalised by the kernel moment (default) and by L^-1
(``SolverConfig.muscl_gradient='linear'``), at one resolution each, CPU, float64 (twenty-ninth session, 2026-12-25).
Usage: python linear_vs_moment.py | grep "^{" > linear_vs_moment.jsonl   (one JSON row per case and normalisation;
Warp's start-up banner also goes to stdout)"""
import dataclasses
import json

import warp as wp

from warp_csph import verify

wp.config.quiet = True
RUNS = [("sod", 400), ("acoustic_2d", 32), ("channel_poiseuille", 20), ("channel_couette", 20),
        ("cylinder_array_05_zeta1", 20), ("cylinder_array_03_zeta1", 30), ("dam_break_full_zeta0", 20)]
for name, res in RUNS:
    base = verify.cases()[name]
    for grad in ("moment", "linear"):
        case = dataclasses.replace(base, config={**base.config, "muscl_gradient": grad})
        row = verify.run_case(case, "muscl", res, "cpu")
        row.pop("_sim", None)
        print(json.dumps({"muscl_gradient": grad, **row}), flush=True)
