"""Second reference method for two generic-solver cases of ``generic.csv``
whose mpmath Taylor shooting (make_generic_references.py) is impractically slow
(a regular singular start, an end singularity of the field): shooting
in double precision with scipy's DOP853 (8th order, rtol 1e-13), Brent on the
end condition, two cut points (or two tolerances) that must agree.  Shares
nothing with the package (imports nothing from ``flowthreshold``).

* spherical-gauss      0.4 exp(-(r/7)^2), spherical: u = r g solves
  A^2 u'' + (S - lambda) u = 0 with u(0) = 0, shot to X, u(X) = 0 (X = 60, 80);
* end-sqrt             0.3 - 0.05 sqrt(x) on [0, 10], Neumann both: shot from
  x = 0 (g = 1, g' = 0; S is finite there, DOP853 refines at the sqrt) to 10,
  g'(10) = 0 (rtol 1e-13 and 1e-12 must agree);
* jop-near-mu2         0.6434 (1 - x/20) on [0, 20], Neumann both, glass beads
  (Jop law, A = 0.48): 1e-4 below mu_2 at x = 0, a wall layer ~0.05 wide and
  lambda ~ 86.  The Riccati variable r = g'/g (g grows by e^380 across the
  domain) shot from both ends (r = 0) to a matching point near the wall, Brent on
  the mismatch; three matching points must agree to 5e-13 relative (the
  reference is good to that, not to the 1e-14 of the others).

The root found is checked to be the ground state (g has no interior zero).
Writes the two rows into generic.csv (merging, like the mpmath script).

Run:  python tests/data/make_generic_ode_references.py   (about a minute)
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

OUT = Path(__file__).with_name("generic.csv")
A2, MU_S = 0.81, 0.272


def shoot(S, x0, X, start, lam, rtol):
    def f(x, y):
        return [y[1], (lam - S(x)) * y[0] / A2]

    sol = solve_ivp(f, (x0, X), start, method="DOP853", rtol=rtol, atol=1e-30, dense_output=True)
    return sol


def ground(S, x0, X, start, end, bracket, rtol=1e-13):
    """The largest lambda in ``bracket`` with end(y(X)) = 0, checked nodeless."""
    F = lambda lam: end(shoot(S, x0, X, start, lam, rtol).y[:, -1])  # noqa: E731
    lo, hi = bracket
    lam = brentq(F, lo, hi, xtol=1e-16, rtol=1e-15, maxiter=200)
    sol = shoot(S, x0, X, start, lam, rtol)
    xs = np.linspace(x0, X, 20001)[1:-1]
    g = sol.sol(xs)[0]
    small = np.nonzero(np.abs(g) < 1e-6 * np.max(np.abs(g)))[0]
    body = g[: small[0]] if small.size else g  # (the decayed tail towards a cut X carries the shot's rounding)
    if np.any(np.diff(np.sign(body)) != 0):
        raise RuntimeError("not the ground state")
    return lam


def jop_near_mu2(xm):
    """The top eigenvalue of A^2 g'' + S g = lambda g, S the Jop source of 0.6434 (1 - x/20),
    Neumann at 0 and 20: r = g'/g from both ends matched at xm."""
    A2j, mu_s, mu_2 = 0.48**2, 0.3819, 0.6435

    def S(x):
        mu = 0.6434 * (1 - x / 20)
        return (mu_2 - mu_s) * (mu - mu_s) / (mu_2 - mu)

    def rhs(x, r, lam):
        return [(lam - S(x)) / A2j - r[0] ** 2]

    def mismatch(lam):
        left = solve_ivp(rhs, (0.0, xm), [0.0], args=(lam,), method="DOP853", rtol=3e-14, atol=1e-14)
        right = solve_ivp(rhs, (20.0, xm), [0.0], args=(lam,), method="DOP853", rtol=3e-14, atol=1e-14)
        return left.y[0, -1] - right.y[0, -1]

    return brentq(mismatch, 85.0, 86.5, xtol=1e-13, rtol=1e-15)


def main():
    out = {}
    S2 = lambda r: 0.4 * math.exp(-((r / 7) ** 2)) - MU_S  # noqa: E731
    v = [ground(S2, 0.0, X, [0.0, 1.0], lambda y: y[0], (-0.0845, -0.082)) for X in (60.0, 80.0)]
    out["spherical-gauss"] = (v, "0.4exp(-(r/7)^2) on 0:inf, spherical")
    S3 = lambda x: 0.3 - 0.05 * math.sqrt(x) - MU_S  # noqa: E731
    v = [ground(S3, 0.0, 10.0, [1.0, 0.0], lambda y: y[1], (-0.09, 0.028), rtol) for rtol in (1e-13, 1e-12)]
    out["end-sqrt"] = (v, "0.3-0.05sqrt(x) on 0:10, Neumann")
    v = [jop_near_mu2(xm) for xm in (0.005, 0.01, 0.02)]
    if max(v) - min(v) > 5e-13 * abs(v[0]):
        raise RuntimeError(f"jop-near-mu2: the matching points disagree {v}")
    out["jop-near-mu2"] = ([v[0], v[0]], "0.6434(1-x/20) on 0:20, Neumann, glass beads (Jop law, A = 0.48); "
                           "Riccati, good to 5e-13")
    rows = {}
    with OUT.open() as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    for name, (vals, note) in out.items():
        if abs(vals[0] - vals[1]) > 2e-14:
            raise RuntimeError(f"{name}: the two solves disagree {vals}")
        rows[name] = {"case": name, "kind": "growth_rate", "value": repr(vals[0]), "note": note + " (DOP853 shooting)"}
        print(name, vals)
    with OUT.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["case", "kind", "value", "note"], lineterminator="\n")
        w.writeheader()
        for r in rows.values():
            w.writerow(r)


if __name__ == "__main__":
    main()
