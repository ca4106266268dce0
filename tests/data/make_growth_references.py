"""Make ``tests/data/growth.csv``: growth rates lambda of g = 0 (phase-grid values)
for annular shear, planar shear with gravity and the vertical chute, linear law,
to >= 20 significant digits, by a method that shares nothing with the package
(imports nothing from ``flowthreshold``).

Method: the growth-rate equation A^2 lap g + (mu(x) - mu_s) g = lambda g is the
threshold equation with mu_s replaced by mu_s + lambda, so lambda at a given
mu_wall is the root of

    h(lambda) = mu_s' + e_thr(mu_s') - mu_wall,   mu_s' = mu_s + lambda,

where e_thr(mu_s') is the first (ground-state) root of the thesis' closed form
(Bessel K of imaginary order, Whittaker W, Airy) for the material with mu_s',
found by ``make_references.first_root`` (a scan upward from 0, then Illinois).
h increases with lambda; it is bracketed below mu_wall - mu_s (where h =
e_thr > 0) by stepping down, and rooted by Illinois (``make_references.refine``,
to 10^(8 - DPS) relative).

Run:  python tests/data/make_growth_references.py   (about 10 minutes on 2 cores)
Columns: configuration, bc, mu_s, A, size, mu_wall, growth_rate (25 digits).
"""

from __future__ import annotations

import csv
import sys
from multiprocessing import Pool
from pathlib import Path

import mpmath as mp

sys.path.insert(0, str(Path(__file__).parent))
from make_references import asym, first_root, refine  # noqa: E402  (independent of the package)

DPS = 32
OUT = Path(__file__).with_name("growth.csv")
MU_S, A = "0.272", "0.9"
SIZES = [1, 2, 5, 20, 200, 1000]
SIZES_ANNULAR = [5, 20, 200, 1000]
"""R <= 2: the ground state is so weakly bound at these mu_wall (mu_s + lambda ~ 1e-4)
that the closed form's first-root scan does not end in reasonable time."""
MU_WALLS = ["0.2", "0.28", "0.35", "0.5"]


def growth_rate(config: str, bc: str, size: float, mu_wall: str) -> str:
    with mp.workdps(DPS):
        mu_s, a, mu_w = mp.mpf(MU_S), mp.mpf(A), mp.mpf(mu_wall)

        def h(lam):
            s = mu_s + lam
            return s + first_root(config, bc, size, s, a) - mu_w

        hi = mu_w - mu_s
        fhi = h(hi)
        step = asym(config, bc, mp.mpf(size), mu_s, a)
        lo = hi - step
        floor = -mu_s * (1 - mp.mpf(10) ** -6)  # the closed forms need mu_s + lambda > 0
        for _ in range(60):
            lo = max(lo, floor)
            flo = h(lo)
            if flo < 0:
                break
            if lo == floor:
                raise RuntimeError(f"no bracket above lambda = -mu_s: {config} {bc} {size} {mu_wall}")
            hi, fhi = lo, flo
            step *= 2
            lo = hi - step
        else:
            raise RuntimeError(f"no bracket: {config} {bc} {size} {mu_wall}")
        return mp.nstr(refine(h, lo, hi, flo, fhi), 25)


def job(args):
    """One case; None where the closed forms cannot reach it (mu_s + lambda <= 0, as
    the chute's Dirichlet ground state at small widths): those points are covered
    by the generic-solver comparison in tests/test_phase.py."""
    try:
        lam = growth_rate(*args)
    except RuntimeError as exc:
        print("skipped:", exc, flush=True, file=sys.stderr)
        return None
    print(*args, lam, flush=True, file=sys.stderr)
    return (*args, lam)


def main() -> None:
    cases = [(c, bc, s, m) for c in ("annular", "shear-gravity", "chute") for bc in ("neumann", "dirichlet")
             for s in (SIZES_ANNULAR if c == "annular" else SIZES) for m in MU_WALLS]
    with Pool(2) as pool:
        rows = pool.map(job, cases, chunksize=1)
    with OUT.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["configuration", "bc", "mu_s", "A", "size", "mu_wall", "growth_rate"])
        for row in rows:
            if row is not None:
                c, bc, s, m, lam = row
                w.writerow([c, bc, MU_S, A, repr(s), m, lam])
    print(f"wrote {sum(r is not None for r in rows)} rows to {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
