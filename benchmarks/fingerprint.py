"""A digest of the engines' results, to show that a refactor left them bit-identical.

Runs a fixed set of cases and prints one SHA-256 line per case (its first 16 hex digits)
and digests over them. Timings are left out; everything else a run returns is in the
digest: metrics, incidents, flights, event counts, chains and modes (floats by ``repr``,
which is exact).

What the cases cover, at densities 10 and 20 of random flights (seed 0; seeds 0 and 1
and a longer window without ``--quick``), and on ring encounters of 3 to 6 aircraft:

* every shipped law (``ripna`` with both rules, ``none``, ``sgta``, ``mvp``, ``vo``) on
  the event engine, and each on the stepped engine;
* every reaction (``grid``, the default, ``onset`` and ``synchronous``), for RIPNA and for
  a law asked at sensor events (MVP);
* noisy observations (position and heading noise), for RIPNA, SGTA, MVP and VO;
* recorded chains and mode logs (one random-flights case and every ring encounter).

The cases come in two sets. The first is the set this script had before it covered MVP,
VO and ``synchronous``; its lines and its digest, the line ``all``, are unchanged, so
they compare with the output of older revisions line by line. The second adds the rest;
the last line, ``every``, is the digest over both sets.

Usage::

    python benchmarks/fingerprint.py            # 78 cases (41 + 37): 37 s CPU, 78 s wall
    python benchmarks/fingerprint.py --quick    # 42 cases (21 + 21): 5.5 s CPU, 12 s wall
    python benchmarks/fingerprint.py --quick --set NAME=VALUE   # every case with NAME=VALUE
    python benchmarks/fingerprint.py --quick --compare NAME=VALUE  # which results it changes

``--compare`` runs every case twice, as ``--set`` gives it and with NAME=VALUE on top,
and prints the cases whose results differ, the parameters aside (a digest always
differs with them).

(one process; measured with /usr/bin/time on 2 cores shared with other work, load
average 7 to 10, so the wall times are high). Compare the last line before and after a
change (or against ``git stash``/a worktree of another revision), or the ``all`` line
against a revision older than the second set: equal digests mean bit-identical results.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Iterator, Mapping
from dataclasses import replace
from typing import Any

from ripna_events.app.runner import result_digest, run_one
from ripna_events.model.params import ParameterError, Params, parse_setting
from ripna_events.model.scenario import ring_encounter


def cases(quick: bool, changes: Mapping[str, Any] | None = None
          ) -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, run_one keyword arguments) of every case, each with parameters ``changes``."""
    base = Params(window=600.0 if quick else 1200.0).updated(changes or {})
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
            p = Params(capture=0.1, tau=0.05).updated({**(changes or {}), "ripna.rule": rule})
            yield (f"ring{n}-s{k}-{rule}", {"params": p, "seed": k, "flights": flights,
                                            "record": True})
            yield (f"ring{n}-s{k}-{rule}-stepped",
                   {"params": replace(p, dt=0.05), "seed": k, "flights": flights,
                    "engine": "stepped", "record": True})


def more_cases(quick: bool, changes: Mapping[str, Any] | None = None
               ) -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, run_one keyword arguments) of the cases added to :func:`cases`.

    The laws MVP and VO, the ``synchronous`` reaction and ``onset`` with the paper rule,
    noise for every avoiding law and the stepped engine for every law; each with
    parameters ``changes``.
    """
    base = Params(window=600.0 if quick else 1200.0).updated(changes or {})
    seeds = (0,) if quick else (0, 1)
    for density in (10, 20):
        for seed in seeds:
            at = {"params": replace(base, density=density), "seed": seed}
            for law in ("mvp", "vo"):
                yield f"d{density}-s{seed}-{law}", {**at, "law": law}
            for reaction in ("onset", "synchronous"):
                p = base.updated({"density": density, "reaction": reaction})
                yield f"d{density}-s{seed}-{reaction}", {"params": p, "seed": seed}
            p = base.updated({"density": density, "reaction": "synchronous"})
            yield f"d{density}-s{seed}-mvp-synchronous", {"params": p, "seed": seed,
                                                          "law": "mvp"}
            noisy = replace(base, density=density, pos_noise=0.1, heading_noise_deg=1.0)
            for law in ("sgta", "mvp", "vo"):
                yield f"d{density}-s{seed}-{law}-noise", {"params": noisy, "seed": seed,
                                                          "law": law}
    stepped = replace(base, density=10, dt=0.5)
    for law in ("none", "sgta", "mvp", "vo"):
        yield f"d10-s0-{law}-stepped", {"params": stepped, "seed": 0, "law": law,
                                        "engine": "stepped"}
    p = stepped.updated({"ripna.rule": "gradient"})
    yield "d10-s0-gradient-stepped", {"params": p, "seed": 0, "engine": "stepped"}


def main(argv: list[str] | None = None) -> int:
    """Print the digest of each case, the digest of the first set and that of both sets."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter of every case (repeatable; default: none)")
    ap.add_argument("--compare", action="append", default=[], metavar="NAME=VALUE",
                    help="print the cases whose results this parameter changes, the "
                         "parameters aside (repeatable; default: print the digests)")
    ns = ap.parse_args(argv)
    try:
        changes = dict(parse_setting(item) for item in ns.set)
        Params().updated(changes).validate()
        other = {**changes, **dict(parse_setting(item) for item in ns.compare)}
        Params().updated(other).validate()
    except ParameterError as exc:
        print(f"fingerprint: --set/--compare: {exc}", file=sys.stderr)
        return 2
    if ns.compare:
        return _compare(ns.quick, changes, other)
    total, every = hashlib.sha256(), hashlib.sha256()
    for first, which in ((True, cases), (False, more_cases)):
        for name, kwargs in which(ns.quick, changes):
            h = result_digest(run_one(**kwargs))
            line = f"{name}:{h}\n".encode()
            if first:
                total.update(line)
            every.update(line)
            print(f"{name:32s} {h[:16]}", flush=True)
        if first:
            print(f"{'all':32s} {total.hexdigest()}", flush=True)
    print(f"{'every':32s} {every.hexdigest()}")
    return 0


def _compare(quick: bool, changes: Mapping[str, Any], other: Mapping[str, Any]) -> int:
    """Print the cases whose results differ between ``changes`` and ``other``."""
    differ, total = [], 0
    for which in (cases, more_cases):
        for (name, kwargs), (_, moved) in zip(which(quick, changes), which(quick, other),
                                              strict=True):
            a, b = run_one(**kwargs), run_one(**moved)
            total += 1
            if result_digest(a) != result_digest(replace(b, params=a.params)):
                differ.append(name)
                print(f"{name:32s} differs", flush=True)
    print(f"{len(differ)} of {total} cases differ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
