"""What a flow configuration is: its stress-ratio field, geometry, walls, size
symbol, routes to the threshold, and the StabilityProblem it poses.

A configuration is one module defining a subclass of :class:`Configuration`
plus one line in ``configurations/__init__.py``.  Everything else (threshold,
critical size, loci, the command line, the generic solver route ``eigen``) works
from the object.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..errors import ConvergenceError, InputError, NoThresholdError, UnresolvedError
from ..materials import Material
from ..numerics.pencil import LAW_END, LAW_TOP
from ..numerics.sem import End, Form, Mesh
from ..stability.problem import StabilityProblem
from ..stability.threshold import Family

METHODS = ("auto", "closed", "spectral", "mpmath", "eigen")
"""Every method name, in one place.  ``auto`` tries a configuration's routes in order."""

METHOD_HELP = {
    "auto": "the configuration's routes in order, the first that meets the tolerance",
    "closed": "the closed form in double precision (exact formula, or scaled Airy functions)",
    "spectral": "symmetric spectral elements on the log-mapped closed-form ODE",
    "mpmath": "the thesis' closed form in mpmath at 30 digits (an oracle; slow)",
    "eigen": "the generic linear-stability solver on the configuration's mu-field",
}

WALL_CONDITIONS = ("neumann", "dirichlet")


@dataclass(frozen=True)
class Walls:
    """Wall conditions on g: ``bc`` at the wall(s) (Neumann g' = 0 or Dirichlet
    g = 0), ``surface`` at a free surface (incline only, else None), and
    ``outer``, the far wall of a finite cell (outer radius or depth), where the
    same condition ``bc`` holds (None: unbounded)."""

    bc: str
    surface: str | None = None
    outer: float | None = None


@dataclass(frozen=True)
class Solve:
    """Raw outcome of one threshold route: the excess mu_wall - mu_s, its error
    estimate (absolute), the route's method name, and its resolution (unknowns
    of a spectral solve, or mpmath digits; None for a formula)."""

    excess: float
    error: float
    method: str
    resolution: int | None = None


@dataclass(frozen=True)
class Route:
    """One way to the threshold: ``solve(size, material, walls, rtol) -> Solve``,
    optionally ``many(sizes, material, walls) -> list[Solve | None]`` for a whole
    locus at once (None where the point is left to ``solve``), and whether a long
    locus should rather be interpolated between solves at Chebyshev nodes in
    log(size) (``interpolate``: the route costs more than an interpolation), from
    how many points (``interpolate_from``: a vectorised form whose cost hardly grows
    with the points is faster than 33-129 nodes below that), and at how many nodes
    the interpolation starts for a range of a given width (``node_start``:
    (largest width of the log(size) range, node count), in order).  ``refine(sizes,
    starts, material, walls, spread)``, a Newton route's ``many`` from a start excess
    given for each size (the interpolant of the nodes already solved, when an
    interpolated locus adds nodes; ``spread`` its estimated relative error).
    ``nested``: the node counts double (n -> 2n - 1, whose points hold n's), each
    count's interpolant starting the next count's solves by ``refine``, skipping the
    counts its coefficients' decay forecasts to fall short (loci.NODES otherwise).
    The default ``node_start``, the linear law's: 25 nodes met 1e-12 on 40 random
    loci of annular shear and shear with gravity over every range up to e^7.1 and
    missed on some from e^7.5."""

    method: str
    solve: Callable[[float, Material, Walls, float], Solve]
    many: Callable[[np.ndarray, Material, Walls], list] | None = None
    refine: Callable[[np.ndarray, np.ndarray, Material, Walls, float], list] | None = None
    interpolate: bool = False
    interpolate_from: int = 0
    node_start: tuple[tuple[float, int], ...] = ((3.0, 17), (7.0, 25), (math.inf, 33))
    nested: bool = False


LAW_NODE_START = ((6.0, 7), (math.inf, 9))
"""Route.node_start of the any-law routes, which are nested (Route.nested): 7 nodes
solved one by one (continued from size to size), then 13, 25, 49, ... each from the
interpolant of the count before, solved at once (numerics.lawroots); over more than
a factor e^6 in size 9, 17, 33, 65, ... (a 200-point locus takes at most 96 nodes: a
glass-bead annulus over 1..1e5 needs 65, the 7-chain would stop short at 49).  The
interpolants' starts on the glass-bead loci over sizes 1..200 (annular shear, chute,
shear with gravity): within 3e-3, 1.2e-2, 9e-5 of the roots from 7 nodes, 3e-5,
6e-4, 2e-7 from 13, 6e-9, 9e-7, 1e-13 from 25; the default 1e-10 takes 49 nodes for
the first two (coefficient tails at 25 / 49: 1.3e-8 / 7e-16 and 2.8e-6 / 5e-12) and
25 for the third (5e-12)."""


@dataclass(frozen=True)
class Outer:
    """A finite cell's far wall: its keyword (``outer_radius``, ``depth``), label,
    and whether it is measured from the origin (a radius, > size) or from the
    wall (a depth, > 0)."""

    name: str
    label: str
    radius: bool


class Configuration:
    """Base class of the flow configurations (see the module docstring).

    Subclasses set the class attributes and implement :meth:`field`,
    :meth:`domain`, :meth:`asymptotic` and :meth:`routes`."""

    name: str = ""
    title: str = ""
    size_symbol: str = "L"
    size_label: str = "size L/d"
    wall_symbol: str = "mu_wall"
    field_text: str = ""
    bcs: tuple[str, ...] = WALL_CONDITIONS
    default_bc: str = "neumann"
    surfaces: tuple[str, ...] = ()
    outer: Outer | None = None
    geometry: str = "cartesian"
    power: float = -2.0 / 3.0
    angle: bool = False
    """Whether the threshold is a slope tan(theta), reported also as an angle."""
    figure_36: bool = False
    """Whether the configuration is one of the four loci of the thesis' Fig. 3.6."""

    # ---------------------------------------------------------------- physics
    def shape(self, x: np.ndarray, size: float) -> np.ndarray:
        """f(x) with mu(x) = mu_wall f(x), f <= 1 with equality at the wall."""
        raise NotImplementedError

    def deficit(self, x: np.ndarray, size: float) -> np.ndarray:
        """1 - f(x), computed without cancellation near the wall (override where
        1 - shape loses digits)."""
        return 1.0 - self.shape(np.asarray(x, float), size)

    def domain(self, size: float, walls: Walls) -> tuple[float, float]:
        raise NotImplementedError

    def ends(self, walls: Walls) -> tuple[str, str]:
        """Conditions at the left and right ends of :meth:`domain`."""
        raise NotImplementedError

    def singular_point(self, size: float) -> float | None:
        """A singularity of the field just outside the domain (mesh grading)."""
        return None

    def origin(self, size: float) -> float:
        """Where the problem's x = 0 lies in the geometry's radius (see StabilityProblem)."""
        return 0.0

    def breakpoints(self, size: float, walls: Walls) -> tuple[float, ...]:
        return ()

    def asymptotic(self, size: float, material: Material, walls: Walls) -> float:
        """The leading large-size excess (a start for root finding)."""
        raise NotImplementedError

    def no_size_effect(self, walls: Walls) -> bool:
        """True when the threshold is mu_s at every size (a uniform field with Neumann everywhere)."""
        return False

    def stabler_when_smaller(self, walls: Walls) -> bool:
        """True when, at every mu_wall, a smaller system is more stable: the field is a
        function of x/size and no wall sits at a fixed distance (no outer wall), so in
        x/size the Rayleigh quotient is A^2 |g'|^2 / size^2 - S(mu) g^2 over a fixed
        weight, and only its first term changes, growing as the size shrinks.  The
        threshold then rises as the size falls, and a size with no threshold below
        mu_max has none at any smaller size."""
        return walls.outer is None

    def routes(self, material: Material, walls: Walls) -> tuple[Route, ...]:
        """The routes ``auto`` tries, in order, for this material and these walls."""
        raise NotImplementedError

    def methods(self) -> tuple[str, ...]:
        """Every method this configuration has, for help texts and validation."""
        raise NotImplementedError

    # ---------------------------------------------------------------- derived
    def walls(self, bc: str | None = None, surface: str | None = None, outer: float | None = None,
              size: float | None = None) -> Walls:
        """Validated wall conditions (defaults filled in)."""
        bc = checks.choice("bc", bc if bc is not None else self.default_bc, self.bcs)
        if surface is not None and not self.surfaces:
            raise InputError(f"surface={surface!r}: a free-surface condition applies to incline only, not {self.name}")
        if self.surfaces:
            surface = checks.choice("surface", surface if surface is not None else self.surfaces[0], self.surfaces)
        if outer is not None:
            if self.outer is None:
                raise InputError(f"a finite far wall applies to annular (outer_radius) and shear-gravity (depth) "
                                 f"only, not {self.name}")
            outer = checks.positive(self.outer.name, outer)
            if self.outer.radius and size is not None and not outer > size:
                raise InputError(f"{self.outer.name}={checks.fmt(outer)} is out of range; allowed: {self.outer.name} > "
                                 f"{self.size_symbol}={checks.fmt(size)}")
        return Walls(bc, surface, outer)

    def field(self, x, mu_wall: float, size: float) -> np.ndarray:
        return mu_wall * self.shape(np.asarray(x, float), size)

    def excess_field(self, x, e: float, size: float, mu_s: float) -> np.ndarray:
        """mu(x) - mu_s at wall excess e = mu_wall - mu_s: e f - mu_s (1 - f), no cancellation."""
        x = np.asarray(x, float)
        return e * self.shape(x, size) - mu_s * self.deficit(x, size)

    def gap_field(self, x, e: float, size: float, material: Material) -> np.ndarray:
        """mu_max - mu(x) at wall excess e (:func:`wall_gap` of the deficit 1 - f)."""
        return wall_gap(self.deficit(np.asarray(x, float), size), e, material)

    def problem(self, mu_wall: float, size: float, material: Material, walls: Walls) -> StabilityProblem:
        """The linear-stability problem of g = 0 at wall stress ratio ``mu_wall``."""
        left, right = self.ends(walls)
        e, mu_s = mu_wall - material.mu_s, material.mu_s
        gap = (lambda x: self.gap_field(x, e, size, material)) if math.isfinite(material.law.mu_max) else None
        return StabilityProblem(lambda x: self.field(x, mu_wall, size), self.domain(size, walls), material,
                                self.geometry, left, right, self.breakpoints(size, walls), self.singular_point(size),
                                excess=lambda x: self.excess_field(x, e, size, mu_s), origin=self.origin(size),
                                gap=gap)

    def family(self, size: float, material: Material, walls: Walls) -> Family:
        """The problems along the excess e = mu_wall - mu_s: mu - mu_s = e f - mu_s (1 - f),
        affine in e (so nothing cancels at large sizes)."""
        left, right = self.ends(walls)
        mu_s = material.mu_s
        f = lambda x: self.shape(np.asarray(x, float), size)  # noqa: E731
        return Family(lambda x, e: (mu_s + e) * f(x), self.domain(size, walls), "excess", material, self.geometry,
                      left, right, self.breakpoints(size, walls), self.singular_point(size),
                      affine=(lambda x: -mu_s * self.deficit(np.asarray(x, float), size), f),
                      derivative=lambda x, e: f(x), excess=lambda x, e: self.excess_field(x, e, size, mu_s),
                      origin=self.origin(size),
                      gap=(lambda x, e: self.gap_field(x, e, size, material))
                      if math.isfinite(material.law.mu_max) else None)

    # ---------------------------------------------------------------- steady flow
    free_surface: bool = False
    """Whether the pressure vanishes at the left end of :meth:`domain` (the incline's free surface)."""
    distance_text: str = "from the moving wall"
    """Where a velocity profile's distance is measured from."""
    reference_text: str = "the moving wall's speed"
    """What a velocity profile is divided by (FlowResult.velocity_ratio)."""
    creeps: bool = False
    """Whether the flow decays over decades into a creeping region (drawn on a log axis)."""
    speed_text: str = ""
    """What the speed v of a steady flow is, in words (the definitions are in docs/model.md)."""

    def pressure(self, size: float) -> Callable[[np.ndarray], np.ndarray] | None:
        """p(x) = P/P_ref on the domain (None: uniform, p = 1)."""
        return None

    def speed_kernel(self, size: float) -> Callable[[np.ndarray], np.ndarray]:
        """k(x) with the dimensionless speed v = int k mu g dx."""
        raise NotImplementedError

    def velocity(self, state, size: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(distance from the reference wall or surface, velocity, reference speed)
        on the nodes of a steady state (velocity in units of d/t, like v)."""
        raise NotImplementedError

    extra_keys: tuple[str, ...] = ()
    """The configuration-specific outputs of a steady flow (results.FLOW_EXTRAS)."""

    def extras(self, state, size: float) -> dict[str, float | None]:
        """Configuration-specific outputs of a steady flow (fixed keys in FlowResult)."""
        return {}

    def growth_rates(self, mu_walls: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                     ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """(growth rates, their estimates, unknowns per solve: 0 for a formula) of g = 0 at the given mu_wall values by the
        configuration's own route where it has one (a closed form, a pencil in its own
        coordinate), meeting ``rtol`` relative to the operator's terms; NaN marks a
        point it leaves to the generic solver, None the whole row."""
        return None

    def local_speed(self, mu_wall: np.ndarray, law) -> np.ndarray | None:
        """v(mu_wall) of the local rheology (the large-size limit) in closed form, or None."""
        return None

    def describe_walls(self, walls: Walls) -> str:
        text = f"bc = {walls.bc}"
        if walls.surface is not None:
            text += f"  surface = {walls.surface}"
        if walls.outer is not None and self.outer is not None:
            text += f"  {self.outer.name} = {walls.outer:g}"
        return text

    def __repr__(self) -> str:
        return f"<configuration {self.name}>"


def wall_gap(c, e, material: Material):
    """mu_max - mu where mu = mu_w f, mu_w = mu_s + e, c = 1 - f:
    (mu_max - mu_w) + mu_w c, without cancellation at the wall, where a law singular at
    mu_max (Jop) needs it."""
    return (material.law.mu_max - material.mu_s - e) + (material.mu_s + e) * c


def law_source(material: Material, f, c, e) -> tuple[np.ndarray, np.ndarray]:
    """S(mu) and dS/dmu where mu = mu_w f (c = 1 - f, both given without cancellation),
    formed from the excess e f - mu_s c and, for a law singular at mu_max, the gap
    :func:`wall_gap`."""
    law = material.law
    ex = e * f - material.mu_s * c
    gap = wall_gap(c, e, material) if math.isfinite(law.mu_max) else None
    S, dS = law.source_pair(ex, gap)
    return np.asarray(S, float), np.asarray(dS, float)


def infinite(walls: Walls) -> float:
    """The far end: the finite cell's, else infinity."""
    return math.inf if walls.outer is None else walls.outer


def eigen_solve(cfg: Configuration, size: float, material: Material, walls: Walls, rtol: float) -> Solve:
    """The ``eigen`` route of every configuration: the generic stability solver on
    the configuration's own mu-field.  A law affine in mu gives the pencil in the
    excess; otherwise (Jop) lambda(e) = 0 is root-found (it increases with e),
    started from the linear-law threshold mapped through the law (by the
    configuration's first linear route: it is only the start, the root is the
    generic solver's own)."""
    from ..stability.threshold import monotone_threshold, pencil_threshold

    if cfg.no_size_effect(walls):
        return Solve(0.0, 0.0, "eigen", None)
    fam = cfg.family(size, material, walls)
    e_as = cfg.asymptotic(size, material, walls)
    if material.law.affine:
        r = pencil_threshold(fam, rtol, guess=1.5 * e_as)
    else:
        from ..materials import LinearLaw

        linear = Material(material.name, material.A, LinearLaw(material.mu_s, material.b))
        try:
            E = cfg.routes(linear, walls)[0].solve(size, linear, walls, 1e-6).excess
        except (ConvergenceError, NoThresholdError):  # only the start: the generic solver's then
            E = eigen_solve(cfg, size, linear, walls, 1e-6).excess
        top = material.law.mu_max - material.mu_s
        try:
            r = monotone_threshold(fam, (0.0, top * (1.0 - LAW_END)), material.law.excess_for_source(E), rtol,
                                   resolvable=top * (1.0 - LAW_TOP) if math.isfinite(top) else None)
        except UnresolvedError as exc:
            raise UnresolvedError(f"the threshold, if there is one, lies within {LAW_TOP:g} (mu_max - mu_s) of "
                                  f"mu_max = {material.law.mu_max:g} (the growth rate is still negative at mu_wall = "
                                  f"{material.mu_s + exc.where:.10g}), closer to the law's pole than the growth rate "
                                  "can be resolved", exc.where) from None
        except NoThresholdError as exc:
            if exc.reason != "never" or exc.where is None or exc.growth_rate is None:
                raise
            # negative at the bracket's end, LAW_END (mu_max - mu_s) short of the pole: at a
            # Dirichlet wall lambda stays bounded up to mu_max (the mode vanishes at the
            # pole), so there is none; at a Neumann wall the pole's layer binds a mode as
            # mu_wall -> mu_max, so one exists, closer to the pole than the bracket reaches
            at = (f"mu_wall = {material.mu_s + exc.where:.10g}, {LAW_END:g} (mu_max - mu_s) below mu_max = "
                  f"{material.law.mu_max:g} (lambda = {exc.growth_rate:.4g} there)")
            if walls.bc == "dirichlet":
                raise NoThresholdError(f"the growth rate stays negative up to {at}: no threshold below it", "never",
                                       exc.growth_rate, exc.where) from None
            raise UnresolvedError(f"the growth rate is still negative at {at}; at a Neumann wall the law's pole "
                                  "binds a mode as mu_wall -> mu_max: the threshold lies above that, closer to the "
                                  "pole than the growth rate is solved", exc.where) from None
    return Solve(r.threshold, r.error_estimate, "eigen", r.resolution)


def eigen_route(cfg: Configuration) -> Route:
    return Route("eigen", lambda size, material, walls, rtol: eigen_solve(cfg, size, material, walls, rtol),
                 interpolate=True)


def law_forms(material: Material, parts: Callable[[Mesh], tuple], left: End, right: End
              ) -> Callable[[Mesh, float], tuple[Form, np.ndarray]]:
    """(mesh, e) -> (the form of -(p g')' - w S(mu_w f) g = sigma w g, d q/d e) for a law
    not affine in mu, ``parts(mesh)`` giving (p, w, f, c = 1 - f) on its element nodes;
    per mesh the form at the first e is kept and the later ones share its stiffness and
    weight (Form.with_potential)."""
    forms: dict[int, tuple] = {}

    def make(mesh: Mesh, e: float) -> tuple[Form, np.ndarray]:
        hit = forms.get(id(mesh))
        if hit is None:
            p, w, f, c = parts(mesh)
            S, dS = law_source(material, f, c, e)
            frm = Form(mesh, p, -w * S, w, left, right)
            forms[id(mesh)] = (mesh, frm, w, f, c)  # the mesh kept: its id stays its own
        else:
            _, base, w, f, c = hit
            S, dS = law_source(material, f, c, e)
            frm = base.with_potential(-w * S)
        return frm, -w * dS * f

    return make


def law_guess(cfg: Configuration, size: float, material: Material, walls: Walls) -> float:
    """A first excess for a law not affine in mu: the linear law's large-size threshold
    (Configuration.asymptotic) mapped through the law (Law.excess_for_source), at most
    half the way to mu_max."""
    e = cfg.asymptotic(size, material, walls)
    top = material.law.mu_max - material.mu_s
    return min(material.law.excess_for_source(e), 0.5 * top) if math.isfinite(top) else e


def continued(cfg: Configuration, solve: Callable[..., Solve]) -> Callable[[np.ndarray, Material, Walls], list]:
    """A ``many`` for a Newton route: ``solve(size, material, walls, rtol, start=e0)``
    from the largest size down, in terms of the law's source at the wall S(e): each
    started where S is the linear law's large-size threshold (Configuration.asymptotic)
    times the ratio of S(root) to it, extrapolated in log size by the parabola through
    the three sizes before (the line through two, the ratio itself after one; 1 at the
    first).  The asymptote carries the size dependence, and S resolves the gap to a
    pole at mu_max, where small sizes' roots crowd: the starts of the 7 nodes of a
    glass-bead locus over 1..200 come within ~2 % of S (they were 4-36 % of the excess
    extrapolated alone at ascending sizes, and at size 1 a start 2 % off in the excess
    lies beyond mu_max).  The start only speeds the solve: each size is solved,
    bracketed and estimated as on its own.  None where the route fails (left to the
    route chain)."""

    def many(sizes: np.ndarray, material: Material, walls: Walls) -> list:
        law = material.law
        sizes = np.asarray(sizes, float)
        out: list = [None] * sizes.size
        done: list[tuple[float, float]] = []  # (log size, log(S(root) / asymptote)) of the last solves
        for k in np.argsort(-sizes, kind="stable").tolist():
            size = float(sizes[k])
            t = math.log(size)
            linear = cfg.asymptotic(size, material, walls)
            y = 0.0
            if len(done) >= 3 and done[-1][0] < done[-2][0] < done[-3][0]:
                (t0, y0), (t1, y1), (t2, y2) = done[-3:]  # the parabola through the last three
                d01, d12 = (y1 - y0) / (t1 - t0), (y2 - y1) / (t2 - t1)
                y = y2 + d12 * (t - t2) + (d12 - d01) / (t2 - t0) * (t - t2) * (t - t1)
            elif len(done) >= 2 and done[-1][0] < done[-2][0]:
                (t0, y0), (t1, y1) = done[-2], done[-1]
                y = y1 + (y1 - y0) / (t1 - t0) * (t - t1)
            elif done:
                y = done[-1][1]
            if done:  # an extrapolation within a factor e of the ratios seen (far off near a pole)
                seen = [r for _, r in done]
                y = min(max(y, min(seen) - 1.0), max(seen) + 1.0)
            try:
                sv = solve(size, material, walls, 0.0, start=law.excess_for_source(linear * math.exp(y)))
            except ConvergenceError:
                continue
            out[k] = sv
            if sv.excess > 0:
                done.append((t, math.log(float(law.source_excess(sv.excess)) / linear)))
        return out

    return many


def stacked_roots(sizes: np.ndarray, starts: np.ndarray, live: np.ndarray, edges: Sequence[np.ndarray],
                  material: Material, parts: Callable[[np.ndarray], Callable], left: End, right: End,
                  fits: Callable[[np.ndarray, np.ndarray], np.ndarray], alone: Callable[[float, float], Solve],
                  truncation: float = 0.0) -> list:
    """An any-law route's ``refine``, once each size ``live[k]`` has its mesh
    ``edges[k]`` (made for its start): the meshes' stacks (:func:`structures`) solved
    at once (numerics.lawroots.law_roots; ``parts(sizes)`` the members' coefficients
    for sizes (S, 1, 1)); a root kept where ``fits(k, coarse root)`` says its mesh was
    made for it, every other size solved by ``alone(size, start)`` (:func:`one_by_one`).
    A Solve per size, None where that fails."""
    from ..numerics.lawroots import law_roots

    top = material.law.mu_max - material.mu_s
    out: list = [None] * sizes.size
    for rows, meshes in structures(edges):
        idx = live[rows]
        try:
            got = law_roots(meshes, parts(sizes[idx][:, None, None]), lambda f, c, e: law_source(material, f, c, e),
                            left, right, starts[idx], top, truncation=truncation, var=material.law)
        except ConvergenceError:
            continue
        ok = np.isfinite(got.value) & fits(rows, got.coarse)
        for k in np.nonzero(ok)[0].tolist():
            out[int(idx[k])] = Solve(float(got.value[k]), float(got.error[k]), "spectral", got.unknowns)
    return one_by_one(out, sizes, starts, alone)


def law_route(cfg: Configuration, solve: Callable[..., Solve], refine: Callable[..., list]) -> Route:
    """The any-law route of a configuration: ``solve(size, material, walls, rtol,
    start=None)`` one size at a time, its locus nodes nested (LAW_NODE_START), the
    first count :func:`continued` and the later ones by ``refine`` from the
    interpolant."""
    return Route("spectral", solve, continued(cfg, solve), refine, interpolate=True, node_start=LAW_NODE_START,
                 nested=True)


def one_by_one(out: list, sizes: np.ndarray, starts: np.ndarray, solve: Callable[[float, float], Solve]) -> list:
    """``out`` with each None solved alone from its start, ``solve(size, e0)``; None
    where that fails (ConvergenceError)."""
    for k, (size, e0) in enumerate(zip(np.asarray(sizes, float).tolist(), np.asarray(starts, float).tolist(),
                                       strict=True)):
        if out[k] is None:
            try:
                out[k] = solve(size, e0)
            except ConvergenceError:
                pass
    return out


STACK_COST = 24.0
"""The fixed cost of solving one stack of meshes at once (numerics.lawroots.law_roots),
and the cost of one size solved alone, in units of one member's work per element
(measured on the glass-bead loci: a stack ~0.6 ms, its members ~0.025 ms per element
each, a size alone ~0.6 ms): what :func:`structures` weighs."""


def structures(edges: Sequence[np.ndarray]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(indices, stacked edges) of the stacks the meshes ``edges`` are solved in: meshes
    of neighbouring element counts share a stack, each padded to the largest count
    (its longest elements halved: a finer mesh than its own, and each member's
    estimate is still its own), where that costs less than a stack each
    (STACK_COST); a group cheaper solved one by one (a lone mesh) is left out, as
    are meshes of fewer than two elements."""
    groups: dict[int, list[int]] = {}
    for k, ed in enumerate(edges):
        if ed.size >= 3:
            groups.setdefault(ed.size - 1, []).append(k)
    counts = sorted(groups)
    # best[j]: the cheapest way to solve the meshes of the first j counts; a stack
    # covers counts i..j-1 at the largest, count j-1, or they are solved alone
    best = [0.0] + [math.inf] * len(counts)
    how: list[tuple[int, bool]] = [(0, False)] * (len(counts) + 1)
    for j in range(1, len(counts) + 1):
        for i in range(j):
            n = sum(len(groups[c]) for c in counts[i:j])
            for stacked, cost in ((True, STACK_COST + n * counts[j - 1]), (False, n * STACK_COST)):
                if best[i] + cost < best[j]:
                    best[j], how[j] = best[i] + cost, (i, stacked)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    j = len(counts)
    while j > 0:
        i, stacked = how[j]
        if stacked:
            rows = [k for c in counts[i:j] for k in groups[c]]
            out.append((np.array(rows), np.stack([_halved(edges[k], counts[j - 1]) for k in rows])))
        j = i
    return out


def _halved(edges: np.ndarray, count: int) -> np.ndarray:
    """``edges`` with the longest element halved until there are ``count``."""
    ed = [float(x) for x in edges]
    while len(ed) - 1 < count:
        k = max(range(len(ed) - 1), key=lambda i: ed[i + 1] - ed[i])
        ed.insert(k + 1, 0.5 * (ed[k] + ed[k + 1]))
    return np.array(ed)
