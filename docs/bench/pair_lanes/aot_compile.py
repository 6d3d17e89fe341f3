"""Compile the contact module of several feature sets for sm_90 (no GPU needed): does the CUDA code build?

Usage: python aot_compile.py <repo root> [first set index]
"""
import sys, time
sys.path.insert(0, sys.argv[1])
import warp as wp
wp.config.quiet = True
from warp_csph.features import Features
from warp_csph.passes import make_passes
sets = [
    dict(dim=2, precision="f32", scheme="csph", moment_correction=True),
    dict(dim=3, precision="f32", scheme="muscl", moment_correction=True),
    dict(dim=2, precision="f64", scheme="muscl", viscous=True, correction=True, boundaries=True, moment_correction=True),
    dict(dim=3, precision="f32", scheme="muscl", elastic=True, strain_normalisation=True, moment_correction=True),
]
for s in sets[int(sys.argv[2]) if len(sys.argv) > 2 else 0:]:
    f = Features(**s)
    k = make_passes(f)
    t = time.time()
    wp.compile_aot_module(k.contact.module, arch=90, module_dir=f"/tmp/scratch/aot/{f.key}", use_ptx=False)
    print(f.key, "ok", round(time.time() - t, 1), "s", flush=True)
