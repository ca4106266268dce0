"""Calibration: the model parameters A, mu_s (and b, through flow rows) that fit
measured thresholds best, with their uncertainties.

Data: rows of (configuration, size, threshold) with optional sigma, bc, depth,
outer_radius and v (the wall speed at which a DEM plateau was read: then the
model value is mu_wall of the steady flow at that speed, not the v -> 0
threshold).  An incline h_stop curve may be given as (angle_deg, H).

Method: weighted nonlinear least squares (scipy.optimize.least_squares, trust
region with bounds) in the parameters u = (log A, mu_s, log b); standard errors
and Wald intervals from the Jacobian at the optimum (scaled by the residual
variance when no sigma is given), a profile-likelihood interval for A (the model
is far from linear in A at small sizes), and a one-line trend test of the
residuals against log(size) (Spearman's rank correlation): one A that cannot fit
the whole range says so.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import checks, configurations
from .configurations.base import Configuration
from .errors import ConvergenceError, FlowThresholdError, InputError
from .materials import DISKS, Material

PARAMETERS = ("A", "mu_s", "b")
Z95 = 1.959963984540054
"""The two-sided 95% point of the normal distribution."""
CHI2_95_1 = 3.841458820694124
"""The 95% point of chi^2 with one degree of freedom (the profile interval's rise)."""
STEP = 1e-6
"""The forward-difference step of the fit's Jacobian: absolute in log A and log b, relative
to max(|mu_s|, 0.01) in mu_s.  The model values are accurate to ~1e-12, so the derivatives
to ~1e-6.  (A step relative to the parameter, scipy's diff_step, vanishes at log A = 0:
the optimiser's first step from A = 0.9 lands there, at A = 1, and every fit of an A
above 1 ended "not determined", its Jacobian 0.)"""
PROFILE_XTOL = 1e-4
"""The profile interval's ends are found to this fraction of A's standard error in log A
(1e-9 before 0.10.2: ~130 of a fit's ~210 model evaluations went into digits the report
does not print)."""
MAX_EVALUATIONS = 400
"""Model evaluations a least-squares fit may take; one that has not converged then is an error."""
TREND_P = 0.01
"""Significance below which a size trend of the residuals is reported."""
TREND_MIN_ROWS = 6
TREND_FLOOR = 1e-10
"""Residuals all below this fraction of the data are the model's own rounding (its
thresholds carry ~1e-12): no trend is read from their ranks."""


@dataclass(frozen=True)
class FitRow:
    """One measurement: the configuration, its size, the measured threshold
    (mu_wall; tan(theta) on the incline), its sigma (None: unweighted), the walls,
    and the wall speed v of a finite-speed plateau (None: a threshold)."""

    configuration: Configuration
    size: float
    value: float
    sigma: float | None = None
    bc: str | None = None
    depth: float | None = None
    outer_radius: float | None = None
    v: float | None = None
    line: int = 0


def _cell(rec: dict, key: str, line: int, required: bool = False) -> float | None:
    raw = rec.get(key)
    if raw is None or (isinstance(raw, str) and raw.strip() == "") or (isinstance(raw, float) and math.isnan(raw)):
        if required:
            raise InputError(f"row {line}: the column {key!r} is empty; allowed: a number")
        return None
    try:
        x = float(raw)
    except (TypeError, ValueError):
        raise InputError(f"row {line}: {key}={raw!r} is not a number; allowed: a number") from None
    if not math.isfinite(x):
        raise InputError(f"row {line}: {key}={raw!r} is not finite; allowed: a finite number")
    return x


def _required(rec: dict, key: str, line: int) -> float:
    x = _cell(rec, key, line, True)
    assert x is not None  # _cell raises for an empty required cell
    return x


def rows_from_records(records: Iterable[dict], configuration: str | Configuration | None = None,
                      first_line: int = 2) -> tuple[FitRow, ...]:
    """FitRows from dicts (CSV rows, pandas ``to_dict("records")``), validated: one
    InputError naming the row (its line in the file) and the allowed range."""
    default = None if configuration is None else configurations.get(configuration)
    out = []
    for k, rec in enumerate(records):
        line = first_line + k
        rec = {str(a).strip(): b for a, b in rec.items() if a is not None}
        name = (rec.get("configuration") or "").strip() if isinstance(rec.get("configuration"), str) else None
        if name:
            try:
                cfg = configurations.get(name)
            except InputError as exc:
                raise InputError(f"row {line}: {exc}") from None
        elif default is not None:
            cfg = default
        else:
            raise InputError(f"row {line}: no configuration; allowed: a 'configuration' column, or --configuration")
        if "angle_deg" in rec and rec.get("angle_deg") not in (None, ""):
            if not cfg.angle:
                raise InputError(f"row {line}: angle_deg applies to incline only, not {cfg.name}")
            ang = _required(rec, "angle_deg", line)
            if not 0 < ang < 90:
                raise InputError(f"row {line}: angle_deg={ang:g} is out of range; allowed: 0 < angle_deg < 90")
            value = math.tan(math.radians(ang))
        else:
            if "threshold" not in rec and "mu_wall" not in rec:
                raise InputError(f"row {line}: no 'threshold' (or 'mu_wall', 'angle_deg') column")
            value = _required(rec, "threshold" if "threshold" in rec else "mu_wall", line)
        size_key = "size" if "size" in rec else ("H" if "H" in rec else None)
        if size_key is None:
            raise InputError(f"row {line}: no 'size' (or 'H') column")
        size = _required(rec, size_key, line)
        if not size > 0:
            raise InputError(f"row {line}: {size_key}={size:g} is out of range; allowed: size > 0")
        if not value > 0:
            raise InputError(f"row {line}: threshold={value:g} is out of range; allowed: threshold > 0")
        sigma = _cell(rec, "sigma", line)
        if sigma is not None and not sigma > 0:
            raise InputError(f"row {line}: sigma={sigma:g} is out of range; allowed: sigma > 0")
        v = _cell(rec, "v", line)
        if v is not None and not 1e-12 <= v <= 1e3:
            raise InputError(f"row {line}: v={v:g} is out of range; allowed: 1e-12 <= v <= 1000")
        bc = rec.get("bc")
        bc = bc.strip() if isinstance(bc, str) and bc.strip() else None
        out.append(FitRow(cfg, size, value, sigma, bc, _cell(rec, "depth", line), _cell(rec, "outer_radius", line),
                          v, line))
    if not out:
        raise InputError("the data hold no rows; allowed: one row per measurement")
    sig = [r.sigma is None for r in out]
    if any(sig) and not all(sig):
        raise InputError("sigma is given on some rows only; allowed: sigma on every row or on none")
    return tuple(out)


def read_rows(path: str | Path, configuration: str | Configuration | None = None) -> tuple[FitRow, ...]:
    """FitRows from a CSV file with a header (see :func:`rows_from_records`)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"data file {str(p)!r} does not exist; allowed: a CSV file with a header")
    try:
        with p.open(newline="") as fh:
            records = list(csv.DictReader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"data file {str(p)!r} is not a readable CSV ({exc}); allowed: a CSV file with a header") \
            from None
    return rows_from_records(records, configuration)


@dataclass(frozen=True)
class Parameter:
    name: str
    value: float
    stderr: float
    ci95: tuple[float, float]
    profile_ci95: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"value": self.value, "stderr": self.stderr, "ci95": list(self.ci95)}
        if self.name == "A":
            d["profile_ci95"] = None if self.profile_ci95 is None else list(self.profile_ci95)
        return d


@dataclass(frozen=True)
class FitResult:
    """Best values and uncertainties (immutable).  ``parameters`` per fitted name;
    ``fixed`` the others' values; ``chi2`` the weighted sum of squares (with
    sigma; else the plain sum), ``chi2_reduced`` chi2/dof when sigma is given;
    ``correlation`` between the fitted parameters (in the order of ``names``);
    ``model`` and ``residuals`` (data - model) per row; ``trend`` None or one
    line; ``material`` the fitted material."""

    names: tuple[str, ...]
    parameters: dict[str, Parameter]
    fixed: dict[str, float]
    chi2: float
    dof: int
    chi2_reduced: float | None
    correlation: np.ndarray = field(repr=False)
    rows: tuple[FitRow, ...] = field(repr=False)
    model: np.ndarray = field(repr=False)
    residuals: np.ndarray = field(repr=False)
    trend: str | None
    material: Material
    evaluations: int
    warnings: tuple[str, ...] = ()

    COLUMNS = ("line", "configuration", "size", "bc", "depth", "outer_radius", "v", "data", "sigma", "model",
               "residual", "normalised_residual")

    def residual_rows(self) -> list[list]:
        out = []
        for r, m, res in zip(self.rows, self.model, self.residuals, strict=True):
            out.append([r.line, r.configuration.name, r.size, r.bc, r.depth, r.outer_radius, r.v, r.value, r.sigma,
                        float(m), float(res), None if r.sigma is None else float(res) / r.sigma])
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"parameters": {n: self.parameters[n].to_dict() for n in self.names}, "fixed": dict(self.fixed),
                "chi2": self.chi2, "dof": self.dof, "chi2_reduced": self.chi2_reduced,
                "correlation": self.correlation.tolist(), "trend": self.trend, "evaluations": self.evaluations,
                "warnings": list(self.warnings),
                "residuals": [dict(zip(self.COLUMNS, row, strict=True)) for row in self.residual_rows()]}


def model_value(row: FitRow, material: Material) -> float:
    """The model's value for one row: the threshold, or mu_wall at the row's v."""
    from .flows import flow
    from .thresholds import threshold

    if row.v is not None:
        return flow(row.configuration, row.size, None, material, v=row.v, bc=row.bc, depth=row.depth,
                    outer_radius=row.outer_radius).mu_wall
    return threshold(row.configuration, row.size, material, bc=row.bc, depth=row.depth,
                     outer_radius=row.outer_radius).threshold


class _Model:
    """u (the fitted parameters in log A, mu_s, log b) -> the model values."""

    def __init__(self, rows: Sequence[FitRow], names: Sequence[str], base: Material):
        self.rows, self.names, self.base = rows, tuple(names), base
        self.w = np.array([1.0 / r.sigma if r.sigma is not None else 1.0 for r in rows])
        self.y = np.array([r.value for r in rows])
        self.evaluations = 0
        self._last: tuple[bytes, np.ndarray] | None = None

    def params(self, u: np.ndarray) -> dict[str, float]:
        p = {"A": self.base.A, "mu_s": self.base.mu_s, "b": self.base.law.b}
        for n, x in zip(self.names, u, strict=True):
            p[n] = math.exp(x) if n in ("A", "b") else float(x)
        return p

    def material(self, u: np.ndarray) -> Material:
        p = self.params(u)
        b = p["b"] if "b" in self.names else None
        return self.base.with_overrides(mu_s=p["mu_s"], A=p["A"], b=b)

    def values(self, u: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        mat = self.material(u)
        return np.array([model_value(r, mat) for r in self.rows])

    def residuals(self, u: np.ndarray) -> np.ndarray:
        key = np.asarray(u, float).tobytes()
        if self._last is not None and self._last[0] == key:  # the Jacobian's base point: evaluated already
            return self._last[1].copy()
        try:
            r = self.w * (self.y - self.values(u))
        except FlowThresholdError:
            # a parameter set that the model cannot evaluate (no threshold in range, a speed not reached):
            # a large residual keeps the optimiser away from it
            r = self.w * np.full(self.y.size, 10.0)
        self._last = (key, r)
        return r.copy()


def _described(values: dict[str, float], names: Sequence[str]) -> str:
    return ", ".join(f"{nm} = {values[nm]:.6g}" for nm in names)


def _least_squares(fun: Callable[[np.ndarray], np.ndarray], start, names: Sequence[str], lo: Sequence[float],
                   hi: Sequence[float], tol: float, gtol: float | None = None, max_nfev: int | None = None):
    """scipy's least_squares (trust region with bounds, ``x_scale="jac"``) on ``fun``
    from ``start`` over the parameters ``names``, with :func:`_jacobian`, xtol = ftol =
    ``tol``, gtol = ``tol`` and max_nfev = MAX_EVALUATIONS unless given."""
    from scipy.optimize import least_squares

    return least_squares(fun, start, jac=_jacobian(fun, names, hi), bounds=(lo, hi), method="trf", x_scale="jac",
                         xtol=tol, ftol=tol, gtol=tol if gtol is None else gtol,
                         max_nfev=MAX_EVALUATIONS if max_nfev is None else max_nfev)


def _jacobian(fun: Callable[[np.ndarray], np.ndarray], names: Sequence[str], hi: Sequence[float]
              ) -> Callable[[np.ndarray], np.ndarray]:
    """The Jacobian of ``fun`` by forward differences of STEP (see there), stepping
    backwards from an upper bound ``hi``."""

    def jac(u: np.ndarray) -> np.ndarray:
        f0 = fun(u)
        J = np.empty((f0.size, u.size))
        for j, nm in enumerate(names):
            h = STEP * (max(abs(float(u[j])), 0.01) if nm == "mu_s" else 1.0)
            v = np.array(u, float)
            v[j] = u[j] + h if u[j] + h <= hi[j] else u[j] - h
            J[:, j] = (fun(v) - f0) / (v[j] - u[j])
        return J

    return jac


def fit(data: Sequence[FitRow] | Iterable[dict], params: Sequence[str] = ("A",), material: Material = DISKS, *,
        configuration: str | Configuration | None = None, progress: Callable[[int, int], None] | None = None
        ) -> FitResult:
    """Fit ``params`` (a subset of A, mu_s, b) to measured thresholds (or
    finite-speed plateaus, rows with v), the others fixed at ``material``'s.

    >>> import flowthreshold as ft
    >>> rows = [{"configuration": "incline", "size": H,
    ...          "threshold": ft.threshold("incline", H, ft.DISKS.with_overrides(A=0.8)).threshold}
    ...         for H in (5, 10, 20, 40)]
    >>> round(fit(rows, ("A",)).parameters["A"].value, 8)
    0.8
    """
    items = list(data)
    rows: tuple[FitRow, ...] = tuple(r for r in items if isinstance(r, FitRow)) \
        if items and all(isinstance(r, FitRow) for r in items) else \
        rows_from_records([r for r in items if isinstance(r, dict)], configuration)
    names = tuple(dict.fromkeys(checks.choice("parameter", p.strip(), PARAMETERS) for p in params))
    if not names:
        raise InputError("no parameter to fit; allowed: one or more of A, mu_s, b")
    if "b" in names and not any(r.v is not None for r in rows):
        raise InputError("b enters only through flow rows (a column v, the wall speed of a plateau); allowed: "
                         "fit b with flow rows")
    if "b" in names and not material.law.affine:
        raise InputError("b applies to the linear law only (the Jop law's b is (mu_2 - mu_s)/I0); allowed: A, mu_s")
    n, k = len(rows), len(names)
    if n < k:
        raise InputError(f"{n} row(s) cannot determine {k} parameter(s); allowed: at least as many rows as parameters")
    # mu_s lies below every true threshold; measured ones scatter by sigma, so the bound is the smallest
    # measured value plus 4 sigma (the smallest value itself would exclude the truth from noisy data)
    smallest = min(r.value + (4.0 * r.sigma if r.sigma is not None else 0.0) for r in rows)
    if "mu_s" not in names:
        below = [r for r in rows if r.value <= material.mu_s]
        if below:
            raise InputError(f"row {below[0].line}: threshold={below[0].value:g} is below mu_s={material.mu_s:g}, "
                             "which the fit keeps fixed; allowed: thresholds above mu_s, or fit mu_s")
    model = _Model(rows, names, material)
    u0, lo, hi = [], [], []
    for nm in names:
        if nm == "A":
            u0.append(math.log(material.A))
            lo.append(math.log(1e-6))
            hi.append(math.log(1e3))
        elif nm == "mu_s":
            u0.append(min(material.mu_s, smallest * (1 - 1e-3)))
            lo.append(1e-4)
            hi.append(smallest * (1 - 1e-9))
        else:
            u0.append(math.log(material.law.b))
            lo.append(math.log(1e-6))
            hi.append(math.log(1e6))
    u0 = np.clip(np.array(u0), np.array(lo) + 1e-12, np.array(hi) - 1e-12)
    sol = _least_squares(model.residuals, u0, names, lo, hi, 1e-14)
    if progress is not None:  # three stages: the fit, the second start, the profile interval
        progress(1, 3)
    rounding = float(np.sum((model.w * TREND_FLOOR * np.abs(model.y)) ** 2))  # chi^2 of the model's own rounding
    if "A" in names and k > 1 and not 2.0 * sol.cost <= rounding:
        # a second start (unless the first fit reached the model's rounding: the global minimum):
        # A fitted alone with the others at the first start's values (a 1-D fit, which finds A
        # from any start; to 1e-8, a start), then all; the fit with the smaller chi^2 is kept
        i = names.index("A")

        def only_A(a: np.ndarray) -> np.ndarray:
            return model.residuals(np.concatenate([u0[:i], a, u0[i + 1:]]))

        alone = _least_squares(only_A, u0[i:i + 1], ("A",), lo[i:i + 1], hi[i:i + 1], 1e-8)
        other = _least_squares(model.residuals, np.concatenate([u0[:i], alone.x, u0[i + 1:]]), names, lo, hi, 1e-14)
        if other.cost < sol.cost:
            sol = other
    if sol.status == 0:  # least_squares stopped at max_nfev
        raise ConvergenceError(f"the fit of {', '.join(names)} did not converge in {MAX_EVALUATIONS} evaluations of "
                               f"the model (at {_described(model.params(sol.x), names)})")
    if progress is not None:
        progress(2, 3)
    u = sol.x
    r = model.residuals(u)
    chi2 = float(r @ r)
    dof = n - k
    weighted = rows[0].sigma is not None
    J = sol.jac
    try:
        cov_u = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        raise ConvergenceError("the fitted parameters are not determined by these data (the Jacobian is singular): "
                               "fit fewer parameters or add rows that constrain them") from None
    # the correlations do not depend on the residual variance: from the unscaled covariance
    # (defined also for an exact fit, dof = 0, whose standard errors are not)
    d = np.sqrt(np.maximum(np.diag(cov_u), 0.0))
    d = np.where(d > 0, d, 1.0)
    corr = cov_u / np.outer(d, d)
    if not weighted:
        cov_u = cov_u * (chi2 / dof if dof > 0 else math.nan)
    se_u = np.sqrt(np.maximum(np.diag(cov_u), 0.0))
    values = model.params(u)
    out: dict[str, Parameter] = {}
    for i, nm in enumerate(names):
        if nm in ("A", "b"):
            val = values[nm]
            ci = (math.exp(u[i] - Z95 * se_u[i]), math.exp(u[i] + Z95 * se_u[i]))
            out[nm] = Parameter(nm, val, val * float(se_u[i]), ci)
        else:
            out[nm] = Parameter(nm, float(u[i]), float(se_u[i]), (float(u[i] - Z95 * se_u[i]),
                                                                   float(u[i] + Z95 * se_u[i])))
    if "A" in names:
        i = names.index("A")
        prof = _profile_interval(model, u, i, chi2, lo, hi, scale=1.0 if weighted else chi2 / max(dof, 1),
                                 se=float(se_u[i]))
        out["A"] = Parameter("A", out["A"].value, out["A"].stderr, out["A"].ci95, prof)
    if progress is not None:
        progress(3, 3)
    mvals = model.values(u)
    res = model.y - mvals
    fixed = {nm: v for nm, v in values.items() if nm not in names and not (nm == "b" and not material.law.affine)}
    warn = tuple(f"{nm} sits at its search bound ({values[nm]:.6g}): its interval is not meaningful"
                 for j, nm in enumerate(names) if min(u[j] - lo[j], hi[j] - u[j]) <= 1e-6 * max(1.0, abs(u[j])))
    if dof == 0:
        warn += ("as many parameters as rows: the fit is exact and has no error estimate",)
    prof = out["A"].profile_ci95 if "A" in names else None
    if prof is not None:
        i = names.index("A")
        for end, bound, side in ((prof[0], lo[i], "below"), (prof[1], hi[i], "above")):
            if end == math.exp(bound):
                warn += (f"the profile interval of A reaches the search bound {end:g}: these data do not bound A "
                         f"{side}",)
    return FitResult(names, out, fixed, chi2, dof, chi2 / dof if weighted and dof > 0 else None, corr, rows, mvals,
                     res, _trend(rows, res), model.material(u), model.evaluations, warn)


def _profile_interval(model: _Model, u: np.ndarray, i: int, chi2: float, lo, hi, scale: float, se: float
                      ) -> tuple[float, float] | None:
    """Where the chi^2 minimised over the other parameters rises by 3.84 (times the
    residual variance when unweighted) on each side of the best log A."""
    from scipy.optimize import brentq

    others = [j for j in range(u.size) if j != i]
    target = chi2 + CHI2_95_1 * scale
    if not (math.isfinite(target) and math.isfinite(se) and se > 0 and target > chi2):
        return None  # no spread to profile: an exact fit (as many rows as parameters, or residuals 0)

    def profile(la: float) -> float:
        if not others:
            r = model.residuals(np.array([la]))
            return float(r @ r) - target

        def sub(w):
            full = u.copy()
            full[i] = la
            full[others] = w
            return model.residuals(full)

        s = _least_squares(sub, u[others], [model.names[j] for j in others], [lo[j] for j in others],
                           [hi[j] for j in others], 1e-12, gtol=1e-8, max_nfev=200)
        return float(2 * s.cost) - target

    if not profile(float(u[i])) < 0:  # the best fit's own profile is not below the target: nothing to bracket
        return None
    ends = []
    for side in (-1.0, 1.0):
        a, step = float(u[i]), 2.0 * se
        for _ in range(40):
            b = min(max(a + side * step, lo[i]), hi[i])
            if profile(b) > 0:
                root = brentq(profile, min(a, b), max(a, b), xtol=PROFILE_XTOL * se, rtol=1e-12)
                ends.append(math.exp(root))
                break
            if b in (lo[i], hi[i]):  # the interval reaches the search bound: A is not bounded on this side
                ends.append(math.exp(b))
                break
            a, step = b, 2.0 * step
        else:
            return None
    return ends[0], ends[1]


def _trend(rows: Sequence[FitRow], residuals: np.ndarray) -> str | None:
    """One line when the residuals trend with log(size) (Spearman, p < TREND_P)."""
    if len(rows) < TREND_MIN_ROWS:
        return None
    from scipy.stats import spearmanr

    sizes = np.log([r.size for r in rows])
    floor = TREND_FLOOR * max(abs(r.value) for r in rows)
    if np.ptp(sizes) == 0 or np.ptp(residuals) == 0 or np.max(np.abs(residuals)) <= floor:
        return None
    rho, p = spearmanr(sizes, residuals)
    if not (math.isfinite(rho) and p < TREND_P):
        return None
    small = "above" if rho < 0 else "below"
    return (f"the residuals trend with size (Spearman rho = {rho:+.2f}, p = {p:.1e}): the data lie {small} the model "
            "at small sizes and the other way at large ones; one set of parameters does not fit the whole range")
