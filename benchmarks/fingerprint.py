"""A digest of the engines' results, to show that a refactor left them bit-identical.

Runs a fixed set of cases (random flights at densities 10 and 20 with every shipped law,
noisy observations, both RIPNA rules and reactions, the stepped engine, recorded chains
and mode logs, and ring encounters of 3 to 6 aircraft) and prints one SHA-256 line per
case and one over all of them. Timings are left out; everything else a run returns is in
the digest: metrics, incidents, flights, event counts, chains and modes (floats by
``repr``, which is exact).

Usage::

    python benchmarks/fingerprint.py            # digests of this tree
    python benchmarks/fingerprint.py --quick    # fewer cases (about a minute)

Compare the last line before and after a change (or against ``git stash``/a worktree of
another revision): equal digests mean bit-identical results.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

from ripna_events.app.runner import result_digest, run_one
from ripna_events.model.params import Params
from ripna_events.model.scenario import ring_encounter


def cases(quick: bool) -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, run_one keyword arguments) of every case."""
    base = Params(window=600.0 if quick else 1200.0)
    seeds = (0,) if quick else (0, 1)
    for density in (10, 20):
        for seed in seeds:
            for law in ("ripna", "none", "sgta"):
                yield (f"d{density}-s{seed}-{law}",
                       {"params": replace(base, density=density), "seed": seed, "law": law})
            yield (f"d{density}-s{seed}-gradient-onset",
                   {"params": base.updated({"density": density, "ripna.rule": "gradient",
                                            "reaction": "onset"}), "seed": seed})
            yield (f"d{density}-s{seed}-noise",
                   {"params": replace(base, density=density, pos_noise=0.1,
                                      heading_noise_deg=1.0), "seed": seed})
            yield (f"d{density}-s{seed}-stepped",
                   {"params": replace(base, density=density, dt=0.5), "seed": seed,
                    "engine": "stepped"})
    yield ("d10-s0-recorded", {"params": replace(base, density=10), "seed": 0,
                               "record": True})
    for k in range(2 if quick else 4):
        n = 3 + k % 4
        flights = ring_encounter(n, seed=k)
        for rule in ("paper", "gradient"):
            p = Params(capture=0.1, tau=0.05).updated({"ripna.rule": rule})
            yield (f"ring{n}-s{k}-{rule}", {"params": p, "seed": k, "flights": flights,
                                            "record": True})
            yield (f"ring{n}-s{k}-{rule}-stepped",
                   {"params": replace(p, dt=0.05), "seed": k, "flights": flights,
                    "engine": "stepped", "record": True})


def main(argv: list[str] | None = None) -> int:
    """Print the digest of each case and, last, the digest of them all."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases")
    ns = ap.parse_args(argv)
    total = hashlib.sha256()
    for name, kwargs in cases(ns.quick):
        h = result_digest(run_one(**kwargs))
        total.update(f"{name}:{h}\n".encode())
        print(f"{name:32s} {h[:16]}", flush=True)
    print(f"{'all':32s} {total.hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
