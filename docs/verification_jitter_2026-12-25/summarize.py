"""Markdown tables of muscl_jitter.py's runs (k_eta_off.jsonl, eta_on.jsonl), one cell per jitter: seed 0 / seed 1."""
import collections
import json
import pathlib

here = pathlib.Path(__file__).parent


def rows(name):
    return [json.loads(line) for line in (here / name).read_text().splitlines() if line.startswith("{")]


def table(name, key, value, transform, fmt):
    groups = collections.defaultdict(dict)
    for r in rows(name):
        groups[key(r)].setdefault(r["jitter"], []).append(transform(r[value]))
    jitters = sorted({j for g in groups.values() for j in g})
    print("| case | " + " | ".join(f"jitter {j:g} D" for j in jitters) + " |")
    print("|---|" + "---|" * len(jitters))
    for k, g in groups.items():
        cells = [" / ".join(fmt % v for v in g[j]) if j in g else "" for j in jitters]
        print(f"| {k} | " + " | ".join(cells) + " |")


table("k_eta_off.jsonl", lambda r: f"k (eta off), floor {r['floor']:g}", "k", float, "%.5f")
print()
table("eta_on.jsonl", lambda r: f"{r['muscl_gradient']}, zeta {r['zeta']:g}, {r['muscl_k']} k: eta_eff / eta - 1 [%]",
      "ratio", lambda x: 100.0 * (x - 1.0), "%+.1f")
