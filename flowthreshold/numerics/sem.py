r"""Symmetric spectral elements for one-dimensional Sturm-Liouville forms.

Every eigenproblem flowthreshold solves is of the form

.. math:: a(g, v) = \int p\, g' v' + \int q\, g v + c_L g(a) v(a) + c_R g(b) v(b)
          = \mu \int r\, g v,

(p > 0, r >= 0), discretised on a mesh of elements with Lagrange polynomials
of degree N at the Legendre-Gauss-Lobatto (LGL) points of each element and LGL
quadrature (so the weight matrix is diagonal).  Elements share their end nodes
(g continuous; g' continuous in the weak sense), a Dirichlet end removes its
node, a Robin end adds c g^2.  The matrices are symmetric, so the eigensolvers
are ``eigh`` (dense) or banded Cholesky with block inverse iteration (many
elements: cost linear in the number of elements); inverse iterations from a known
shift factor with LAPACK's banded Cholesky (bandwidth the degree).  A family of
forms that differ only in their potential (:class:`FormFamily`) shares the
stiffness, so a member is one diagonal update.

The eigenvalue returned is not the eigensolver's: it is the Rayleigh quotient
of the eigenvector, summed element by element from quadrature terms
(:meth:`Form.quotient`).  The quotient is stationary at the eigenvector, so
its error is the square of the vector's, and its terms are sums of squares, so
rounding stays at a few eps of their size, while the eigensolver's own
eigenvalue carries eps times the matrix norm (~1e-13 relative measured on the
annular pencil, against ~1e-15 for the quotient).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np

from ..errors import ConvergenceError
from .errormodel import EPS
from .lapack import lapack as _lapack

DENSE_MAX = 160
"""Above this many unknowns the banded solver is used (dense eigh is O(n^3))."""
DENSE_FALLBACK_MAX = 1600
"""Where the banded block inverse iteration does not settle (the lowest eigenvalues
clustered at the edge of a continuous spectrum), a dense eigensolve up to this many
unknowns takes over (0.07 s at 800, 0.45 s at 1,600, 3.6 s at 3,000, one thread: a
growth rate may take it in each of its adaptation rounds)."""
DENSE_STEPS_1000 = 250
"""What the dense eigensolve costs in block inverse-iteration steps at 1,000 unknowns
(measured, one thread: 107 ms against 0.46 ms a step at 960, 294 against 0.64 at
1,416; it grows as n^2).  Where the dense fallback exists, the iteration hands over
as soon as its convergence rate, measured over the last 10 steps, says it would not
settle within that many steps (a cluster at a continuum's edge: 68-490 steps, or
none in 500, were measured on annular phase rows at R < 0.5 d)."""


@dataclass(frozen=True)
class Rule:
    """LGL points ``x`` on [-1, 1], weights ``w``, differentiation matrix ``D``
    and ``to_legendre`` (nodal values -> Legendre coefficients)."""

    N: int
    x: np.ndarray
    w: np.ndarray
    D: np.ndarray
    to_legendre: np.ndarray
    DT: np.ndarray


def _legendre(N: int, x: np.ndarray) -> np.ndarray:
    P = np.empty((N + 1, x.size))
    P[0] = 1.0
    if N >= 1:
        P[1] = x
    for k in range(2, N + 1):
        P[k] = ((2 * k - 1) * x * P[k - 1] - (k - 1) * P[k - 2]) / k
    return P


@cache
def _band_index(N: int) -> tuple[np.ndarray, np.ndarray]:
    """For an element of degree N: the band row d and the local column i of every
    sub-diagonal entry (i + d, i) of the element block, d = 1..N (flat arrays)."""
    d = np.concatenate([np.full(N + 1 - k, k) for k in range(1, N + 1)])
    i = np.concatenate([np.arange(N + 1 - k) for k in range(1, N + 1)])
    for a in (d, i):
        a.setflags(write=False)
    return d, i


@lru_cache(maxsize=256)
def _node_index(E: int, N: int) -> np.ndarray:
    idx = np.arange(E)[:, None] * N + np.arange(N + 1)[None, :]
    idx.setflags(write=False)
    return idx


@lru_cache(maxsize=64)
def _unit_stiffness(N: int) -> np.ndarray:
    """D^T diag(w) D of the degree-N LGL rule: the element stiffness of p = 1 on [-1, 1]."""
    R = rule(N)
    K = (R.DT * R.w[None, :]) @ R.D
    K.setflags(write=False)
    return K


@lru_cache(maxsize=64)
def _free_band_gather(E: int, N: int, start: int, stop: int) -> tuple[np.ndarray, np.ndarray]:
    """For E elements of degree N with the free nodes start:stop: (take, put) taking the
    elements' sub-diagonal entries (E blocks in :func:`_band_index` order, flat) to the
    lower banded storage (N+1, stop - start) of the free nodes, flat; the entries of a
    removed node or past the last free row are left out."""
    d, i = _band_index(N)
    m = stop - start
    col = (np.arange(E)[:, None] * N + i).ravel() - start  # the entry (row col + d, column col), free numbering
    dd = np.tile(d, E)
    keep = (col >= 0) & (col + dd < m)
    take, put = np.nonzero(keep)[0], (dd * m + col)[keep]
    for a in (take, put):
        a.setflags(write=False)
    return take, put


@lru_cache(maxsize=64)
def _unit_band(E: int, N: int, start: int, stop: int) -> np.ndarray:
    """(E, (N + 1) (stop - start)): row e the sub-diagonal entries of element e's unit
    stiffness block (p = 1 on [-1, 1]: D^T diag(w) D) placed in the flat lower banded
    storage of the free nodes start:stop (:func:`_free_band_gather`): a stack's banded
    stiffness of a constant p is then (p / h) @ this."""
    W_sub, _ = _block_band(N)
    take, put = _free_band_gather(E, N, start, stop)
    K = (N + 1) * (N + 2) // 2 - (N + 1)  # the entries per block below the diagonal
    vals = np.tile(rule(N).w @ W_sub, E)
    out = np.zeros((E, (N + 1) * (stop - start)))
    out[take // K, put] = vals[take]
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def _block_band(N: int) -> tuple[np.ndarray, np.ndarray]:
    """(W_sub, W_diag) of the degree-N LGL rule: row k the products D_ki D_kj of the
    element block's sub-diagonal entries (i + d, i) in :func:`_band_index` order, and
    of its diagonal ones, so that c @ W is D^T diag(c) D's entries (the block of the
    nodal coefficient c = w p / h, one matrix product for many elements)."""
    D = rule(N).D
    d, i = _band_index(N)
    j = np.arange(N + 1)
    W_sub, W_diag = D[:, i + d] * D[:, i], D[:, j] * D[:, j]
    for a in (W_sub, W_diag):
        a.setflags(write=False)
    return W_sub, W_diag


def _on_nodes(name: str, val, shape: tuple[int, ...]) -> np.ndarray:
    """A coefficient (scalar or array) as a float array of ``shape``; ConvergenceError
    if it is not finite."""
    if np.ndim(val) == 0:
        if not math.isfinite(val):
            raise ConvergenceError(f"a coefficient ({name}) of the discretised problem is not finite")
        return np.full(shape, float(val))
    a = np.asarray(val, float)
    if not np.isfinite(a).all():
        raise ConvergenceError(f"a coefficient ({name}) of the discretised problem is not finite")
    return a if a.shape == shape else np.broadcast_to(a, shape)


@lru_cache(maxsize=256)
def _free_block_gather(E: int, N: int, start: int, stop: int) -> tuple[np.ndarray, np.ndarray]:
    """For E element blocks (E, N+1, N+1) of degree N, flat, and the free nodes
    start:stop: (source, destination) of every sub-diagonal entry kept in the lower
    banded storage (N+1, stop - start), flat (:func:`_free_band_gather`)."""
    d, i = _band_index(N)
    take, put = _free_band_gather(E, N, start, stop)
    src = (np.arange(E)[:, None] * (N + 1) ** 2 + (i + d) * (N + 1) + i).ravel()[take]
    src.setflags(write=False)
    return src, put


def _assembled(v: np.ndarray, N: int) -> np.ndarray:
    """(..., E, N+1) element-node values of degree-N elements summed onto the
    (..., E N + 1) global nodes (an element's last node is the next one's first):
    one mesh by np.bincount (the fastest for one), a stack by slices."""
    lead, E = v.shape[:-2], v.shape[-2]
    if not lead:
        return np.bincount(_node_index(E, N).ravel(), weights=v.ravel(), minlength=E * N + 1)
    out = np.empty((*lead, E * N + 1))
    out[..., :-1] = v[..., :N].reshape(*lead, E * N)  # each element's first N nodes: distinct
    out[..., -1] = 0.0
    out[..., N::N] += v[..., N]  # and its last
    return out


@lru_cache(maxsize=64)
def rule(N: int) -> Rule:
    """The degree-N LGL rule (Newton on (1 - x^2) P_N'(x) from Chebyshev points;
    Kopriva, Implementing Spectral Methods, alg. 25), symmetrised exactly."""
    if N < 1:
        raise ValueError("LGL rule needs N >= 1")
    x = -np.cos(np.pi * np.arange(N + 1) / N)
    for _ in range(100):
        P = _legendre(N, x)
        dx = (x * P[N] - P[N - 1]) / ((N + 1) * P[N])
        dx[0] = dx[-1] = 0.0
        x = x - dx
        if np.max(np.abs(dx)) <= 1e-16:
            break
    x = 0.5 * (x - x[::-1])
    x[0], x[-1] = -1.0, 1.0
    P = _legendre(N, x)
    LN = P[N]
    w = 2.0 / (N * (N + 1) * LN**2)
    dif = x[:, None] - x[None, :]
    np.fill_diagonal(dif, 1.0)
    D = (LN[:, None] / LN[None, :]) / dif
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))  # exact zero row sums: constants differentiate to 0
    to_leg = np.linalg.inv(P.T)
    DT = np.ascontiguousarray(D.T)
    for a in (x, w, D, to_leg, DT):
        a.setflags(write=False)
    return Rule(N, x, w, D, to_leg, DT)


@lru_cache(maxsize=64)
def coarsening(fine: int, coarse: int) -> np.ndarray:
    """(fine + 1, fine + 1): the nodal values of a degree-``fine`` polynomial on its LGL
    points -> the values there of its interpolant at the degree-``coarse`` LGL points.
    The end points are LGL points of both degrees, so the end rows are exact unit rows
    (elements stay continuous)."""
    Rf, Rc = rule(fine), rule(coarse)
    at_coarse = _legendre(fine, Rc.x).T @ Rf.to_legendre
    back = _legendre(coarse, Rf.x).T @ Rc.to_legendre
    C = back @ at_coarse
    C[0], C[-1] = 0.0, 0.0
    C[0, 0] = C[-1, -1] = 1.0
    C.setflags(write=False)
    return C


@lru_cache(maxsize=64)
def integration_matrix(N: int) -> np.ndarray:
    """(N+1, N+1) matrix Q with (Q f)_i = int_{-1}^{x_i} f for the degree-N
    interpolant of nodal values f at the LGL points (exact for polynomials: through
    Legendre coefficients, int P_k = (P_{k+1} - P_{k-1}) / (2k + 1))."""
    R = rule(N)
    P = _legendre(N + 1, R.x)  # P_0 .. P_{N+1} at the nodes
    anti = np.zeros((N + 1, N + 1))  # column k: int_{-1}^{x} P_k at the nodes
    anti[:, 0] = R.x + 1.0
    for k in range(1, N + 1):
        anti[:, k] = (P[k + 1] - P[k - 1]) / (2 * k + 1)
    Q = anti @ R.to_legendre
    Q.setflags(write=False)
    return Q


def element_nodes(edges: np.ndarray, order: int) -> np.ndarray:
    """(..., E, N+1) coordinates of the degree-``order`` LGL points of every element
    of the meshes with ``edges`` (..., E + 1) (ascending)."""
    x = rule(order).x
    return edges[..., :-1, None] + (0.5 * (edges[..., 1:] - edges[..., :-1]))[..., None] * (x + 1.0)


@dataclass(frozen=True)
class Mesh:
    """Element edges (ascending, finite) and the polynomial degree per element."""

    edges: np.ndarray
    order: int

    def __post_init__(self) -> None:
        e = np.array(self.edges, float)
        if e.ndim != 1 or e.size < 2:
            raise ValueError("mesh edges must be finite and strictly increasing")
        half = 0.5 * (e[1:] - e[:-1])
        if not (half > 0).all() or not np.isfinite(e).all():
            raise ValueError("mesh edges must be finite and strictly increasing")
        e.setflags(write=False)
        half.setflags(write=False)
        object.__setattr__(self, "edges", e)
        object.__setattr__(self, "_half", half)

    @property
    def elements(self) -> int:
        return self.edges.size - 1

    @property
    def size(self) -> int:
        """Number of nodes (unknowns before boundary conditions)."""
        return self.elements * self.order + 1

    @property
    def half(self) -> np.ndarray:
        return self._half  # type: ignore[attr-defined]

    def element_nodes(self) -> np.ndarray:
        """(E, N+1) physical coordinates of every element's LGL points."""
        return element_nodes(self.edges, self.order)

    def field_nodes(self) -> np.ndarray:
        """:meth:`element_nodes` with the two end nodes of each element moved into it
        by 1e-13 of its width, where a field is evaluated: at a breakpoint each
        element then sees its own side of a jump (the move changes a smooth field's
        quadrature by ~1e-13 of its variation across the element)."""
        x = self.element_nodes()
        d = 1e-13 * (2.0 * self.half)
        x[:, 0] += d
        x[:, -1] -= d
        return x

    def index(self) -> np.ndarray:
        """(E, N+1) global node numbers (read-only, shared)."""
        return _node_index(self.elements, self.order)

    def nodes(self) -> np.ndarray:
        """All node coordinates, ascending (shared end nodes once)."""
        out = np.empty(self.size)
        out[self.index()] = self.element_nodes()
        return out

    def integral(self, f: np.ndarray) -> float:
        """int f over the mesh for f on :meth:`element_nodes` (E, N+1), LGL quadrature."""
        return float(np.sum(rule(self.order).w[None, :] * self.half[:, None] * f))

    def cumulative(self, f: np.ndarray) -> np.ndarray:
        """(E, N+1) values of int_{a}^{x} f at every element node, for f on
        :meth:`element_nodes` (exact for the piecewise interpolant)."""
        Q = integration_matrix(self.order)
        inner = (f @ Q.T) * self.half[:, None]
        start = np.concatenate([[0.0], np.cumsum(inner[:, -1])[:-1]])
        return inner + start[:, None]

    def grading(self) -> float:
        """Domain length over the smallest element."""
        return float(_grading(self.edges, self.half))

    def with_order(self, order: int) -> Mesh:
        if order == self.order:
            return self
        m = object.__new__(Mesh)  # the same (validated) edges
        object.__setattr__(m, "edges", self.edges)
        object.__setattr__(m, "order", order)
        object.__setattr__(m, "_half", self._half)  # type: ignore[attr-defined]
        return m

    def split(self, which) -> Mesh:
        """Bisect the elements whose indices are in ``which``."""
        which = np.asarray(sorted(set(int(i) for i in which)), int)
        if which.size == 0:
            return self
        mids = 0.5 * (self.edges[which] + self.edges[which + 1])
        return Mesh(np.sort(np.concatenate([self.edges, mids])), self.order)


def subdivided(edges, longest: float) -> np.ndarray:
    """``edges`` with every element longer than ``longest`` cut into equal parts (a few
    elements: plain floats, ~5x faster than array operations at this size)."""
    ed = [float(x) for x in edges]
    out = ed[:1]
    for a, b in zip(ed[:-1], ed[1:], strict=False):
        k = max(math.ceil((b - a) / longest - 1e-9), 1)
        h = (b - a) / k
        out.extend(i * h + a for i in range(1, k))
        out.append(b)
    return np.array(out)


def interpolant_at(edges: np.ndarray, order: int, g: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The piecewise degree-``order`` interpolant of the nodal values ``g`` (full, on the
    mesh with ``edges``) at the points ``x`` (through each element's Legendre
    coefficients); 0 beyond the last edge (a decayed mode), the first element's
    polynomial before the first."""
    R = rule(order)
    x = np.asarray(x, float)
    E = edges.size - 1
    el = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, E - 1)
    xi = np.clip((2.0 * x - (edges[el] + edges[el + 1])) / (edges[el + 1] - edges[el]), -1.0, 1.0)
    C = g[_node_index(E, order)] @ R.to_legendre.T  # (E, N+1) Legendre coefficients
    out = np.sum(C[el].T * _legendre(order, xi), axis=0)
    out[x > edges[-1]] = 0.0
    return out


def geometric_edges(first: float, last: float, ratio: float = 4.0) -> np.ndarray:
    """[0, first, ..., last] with elements growing geometrically by at most ``ratio``
    (just [0, last] when ``first`` is not below ``last``)."""
    if not first < last:
        return np.array([0.0, last])
    k = int(math.ceil(math.log(last / first) / math.log(ratio)))
    step = (math.log(last) - math.log(first)) / k  # as np.geomspace, on plain floats (a few edges)
    return np.array([0.0, first, *(math.exp(math.log(first) + i * step) for i in range(1, k)), last])


def graded_into(edges: np.ndarray, width: float, ratio: float = 4.0) -> np.ndarray:
    """``edges`` with elements added towards the first edge, shrinking by ``ratio``,
    until the first is at most ``width`` long (a layer at the left end)."""
    if not width < edges[1] - edges[0]:
        return edges
    first = edges[1] - edges[0]
    k = int(math.ceil(math.log(first / width) / math.log(ratio)))
    added = [x for x in (edges[0] + first * ratio ** -j for j in range(k, 0, -1)) if x > edges[0]]
    return np.concatenate([edges[:1], added, edges[1:]])


@dataclass(frozen=True)
class End:
    """One end of a form: ``dirichlet`` removes the node; otherwise ``robin``
    is the coefficient c of the boundary term c g(end)^2 (0: natural/Neumann)."""

    dirichlet: bool = False
    robin: float = 0.0


NATURAL = End()
DIRICHLET = End(dirichlet=True)


class Form:
    """The discrete form a(g, g), m(g, g) of the module docstring on a mesh.

    ``p``, ``q``, ``r`` are arrays on :meth:`Mesh.element_nodes` (E, N+1) or
    scalars."""

    def __init__(self, mesh: Mesh, p, q, r, left: End = NATURAL, right: End = NATURAL):
        R = rule(mesh.order)
        E, N = mesh.elements, mesh.order
        shape = (E, N + 1)
        self.mesh = mesh
        self.p, self.q, self.r = _on_nodes("p", p, shape), _on_nodes("q", q, shape), _on_nodes("r", r, shape)
        h = mesh.half
        self.h = h
        self.idx = mesh.index()
        n = mesh.size
        wq = R.w[None, :] * h[:, None]  # quadrature weights, physical
        self.wq = wq
        # element stiffness blocks: (2/h) D^T diag(w p) D  (D on [-1, 1], so d/dx = D / h)
        if np.ndim(p) == 0:  # a constant p: the unit block scaled
            self.Ke = (float(p) / h)[:, None, None] * _unit_stiffness(N)[None]
        else:
            self.Ke = (R.DT[None, :, :] * (R.w[None, :] * self.p / h[:, None])[:, None, :]) @ R.D
        wqq = wq * self.q
        self.qd, self.qabs, self.rd = _assembled(wqq, N), _assembled(np.abs(wqq), N), _assembled(wq * self.r, N)
        self.bd = np.zeros(n)
        self.bd[0] += left.robin
        self.bd[-1] += right.robin
        self.free = np.arange(1 if left.dirichlet else 0, n - 1 if right.dirichlet else n)
        self.left, self.right = left, right
        self.rule = R

    def with_potential(self, q) -> Form:
        """The same form with another potential ``q`` (the stiffness, weight and ends
        shared, not recomputed): a family a(g, g) - t b(g, g) along t."""
        new = object.__new__(Form)
        new.__dict__.update(self.__dict__)
        new.q = _on_nodes("q", q, self.q.shape)
        wq, N = self.wq * new.q, self.mesh.order
        new.qd, new.qabs = _assembled(wq, N), _assembled(np.abs(wq), N)
        return new

    # ---------------------------------------------------------------- matrices
    @property
    def unknowns(self) -> int:
        return int(self.free.size)

    def _stiffness_dense(self) -> np.ndarray:
        """The assembled stiffness on all nodes (cached; copied by the callers)."""
        K = getattr(self, "_Kd", None)
        if K is None:
            n, N = self.mesh.size, self.mesh.order
            K = np.zeros((n, n))
            for e in range(self.mesh.elements):
                s = slice(e * N, e * N + N + 1)
                K[s, s] += self.Ke[e]
            self._Kd = K
        return K

    def dense(self, shift: float = 0.0, weight_shift: np.ndarray | None = None) -> np.ndarray:
        """a - shift m (plus diag(weight_shift) if given) on the free nodes."""
        n = self.mesh.size
        A = self._stiffness_dense().copy()
        d = self.qd + self.bd - shift * self.rd
        if weight_shift is not None:
            d = d + weight_shift
        A[np.diag_indices(n)] += d
        f = self.free
        if f.size == n:
            return A
        start = 1 if self.left.dirichlet else 0
        stop = n - 1 if self.right.dirichlet else n
        return A[start:stop, start:stop].copy()

    def _free_range(self) -> tuple[int, int]:
        """The free nodes are start:stop (a Dirichlet end drops its end node)."""
        return (1 if self.left.dirichlet else 0), self.mesh.size - (1 if self.right.dirichlet else 0)

    def _stiffness_banded_free(self) -> np.ndarray:
        """The stiffness on the free nodes in LAPACK lower banded storage (cached): the
        element blocks' entries gathered (:func:`_free_block_gather`: a removed end
        node's entries and those past the last free row left 0), their diagonals summed
        at the shared nodes."""
        K = getattr(self, "_Kbf", None)
        if K is None:
            E, N = self.mesh.elements, self.mesh.order
            start, stop = self._free_range()
            m = stop - start
            src, put = _free_block_gather(E, N, start, stop)
            K = np.zeros((N + 1) * m)
            K[put] = self.Ke.ravel()[src]
            K[:m] = _assembled(np.diagonal(self.Ke, axis1=1, axis2=2), N)[start:stop]
            K = K.reshape(N + 1, m)
            self._Kbf = K
        return K

    def banded(self, shift: float = 0.0, weight_shift: np.ndarray | None = None) -> np.ndarray:
        """a - shift m in LAPACK lower banded storage (N + 1, n_free): ab[i - j, j] = A[i, j]."""
        start, stop = self._free_range()
        ab = self._stiffness_banded_free().copy()
        diag = self.qd[start:stop] + self.bd[start:stop] - shift * self.rd[start:stop]
        if weight_shift is not None:
            diag = diag + weight_shift[start:stop]
        ab[0] += diag
        return ab

    def mass(self) -> np.ndarray:
        return self.rd[self.free]

    def full(self, g_free: np.ndarray) -> np.ndarray:
        g = np.zeros(self.mesh.size if g_free.ndim == 1 else (self.mesh.size, g_free.shape[1]))
        g[self.free] = g_free
        return g

    def coarsened(self, g: np.ndarray, degree: int) -> np.ndarray:
        """The nodal vector(s) ``g`` (full, or rows of free unknowns) with every element's
        polynomial replaced by its interpolant at the degree-``degree`` LGL points
        (:func:`coarsening`): a vector of the degree-``degree`` space on this mesh."""
        return _coarsened(g, self.mesh.size, self.free, self.idx, self.mesh.order, degree)

    # ---------------------------------------------------------------- quotients
    def parts(self, g: np.ndarray) -> tuple[float, float, float, float, float]:
        """(kinetic, potential, boundary, weight, |potential|) of the full nodal vector g."""
        kin, pot, bnd, wt, pabs = _terms(g, self.idx, self.rule.D, self.h, self.wq, self.p, self.qd, self.qabs,
                                         self.bd, self.rd)
        return float(kin), float(pot), float(bnd), float(wt), float(pabs)

    def quotient(self, g: np.ndarray) -> tuple[float, float]:
        """Rayleigh quotient a(g, g)/m(g, g) and the size of its terms
        (|kinetic| + |potential| + |boundary|)/m, the scale of its rounding."""
        return _ratios(*self.parts(g))

    def tails(self, g: np.ndarray) -> np.ndarray:
        """Per element, the size of the two highest Legendre coefficients of g
        relative to max |g| (the resolution of g in that element)."""
        c = g[self.idx] @ self.rule.to_legendre.T
        top = float(np.max(np.abs(g))) or 1.0
        return np.max(np.abs(c[:, -2:]), axis=1) / top


def _terms(G, idx, D, h, wq, p, qd, qabs, bd, rd):
    """(kinetic, potential, boundary, weight, |potential|) of the nodal vector(s) G
    (..., n): element node numbers ``idx``, differentiation matrix ``D``, half-widths
    ``h`` (..., E), quadrature weights ``wq`` and ``p`` (..., E, N+1), the assembled
    potential, |potential| and weight diagonals (..., n) and the boundary terms (n)."""
    ge = G[..., idx]
    dg = (ge @ D.T) / h[..., None]
    g2 = G * G
    return np.add.reduce(wq * p * dg * dg, axis=(-2, -1)), _dot(g2, qd), g2 @ bd, _dot(g2, rd), _dot(g2, qabs)


def _dot(a: np.ndarray, b: np.ndarray):
    """The dot product over the last axis, broadcast over the others (a scalar for vectors)."""
    return a @ b if a.ndim == 1 else (a[..., None, :] @ b[..., :, None])[..., 0, 0]


def _ratios(kin, pot, bnd, wt, pabs):
    """(Rayleigh quotient, size of its terms) from :func:`_terms`; ConvergenceError
    for a vector without weight."""
    if not (wt > 0 if isinstance(wt, float) else np.all(wt > 0)):
        raise ConvergenceError("the eigenvector has no weight (degenerate discretisation)")
    return (kin + pot + bnd) / wt, (kin + pabs + abs(bnd)) / wt


def _grading(edges: np.ndarray, half: np.ndarray):
    """Domain length over the smallest element, of the mesh(es) with ``edges`` (..., E + 1)
    and element half-widths ``half`` (..., E)."""
    return (edges[..., -1] - edges[..., 0]) / (2.0 * np.min(half, axis=-1))


def _coarsened(g: np.ndarray, n: int, free: np.ndarray, idx: np.ndarray, order: int, degree: int) -> np.ndarray:
    """:meth:`Form.coarsened` for vectors of ``n`` nodes (full) or rows of the ``free``
    unknowns, element node numbers ``idx``."""
    C = coarsening(order, degree)
    if g.shape[-1] == n:
        G = np.array(g, float)
    else:
        G = np.zeros((*g.shape[:-1], n))
        G[..., free] = g
    G[..., idx] = G[..., idx] @ C.T
    return G if g.shape[-1] == n else G[..., free]


class FormFamily:
    """The forms a(g, g) - t b(g, g) with the weight m of one form, along t: they share
    the stiffness, so a member's banded matrix is one diagonal update, and the
    Rayleigh quotients of many members are summed at once (as :meth:`Form.quotient`,
    term by term)."""

    def __init__(self, form: Form, b) -> None:
        self.form = form
        self.b = np.broadcast_to(np.asarray(b, float), form.q.shape)
        self.bdiag = _assembled(form.wq * self.b, form.mesh.order)
        self.bfree = self.bdiag[form.free]
        self.mass = form.mass()
        self.ab0 = form.banded(0.0) if form.mesh.elements >= 2 else None

    @property
    def unknowns(self) -> int:
        return self.form.unknowns

    def member(self, t: float) -> Form:
        return self.form.with_potential(self.form.q - t * self.b)

    def factor(self, t: float, shift: float):
        """r -> (a - t b - shift m)^-1 r (banded Cholesky), or None when that matrix is
        not positive definite (``shift`` is not below the member's lowest eigenvalue)."""
        if self.ab0 is None:
            return _factor(self.member(t), shift)
        ab = self.ab0.copy()
        ab[0] -= t * self.bfree + shift * self.mass
        return _banded_solver(ab)

    def quotients(self, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rayleigh quotients and the sizes of their terms of the members at ``t`` for
        the vectors ``x`` (one row of free unknowns each)."""
        f = self.form
        t = np.asarray(t, float)
        G = np.zeros((x.shape[0], f.mesh.size))
        G[:, f.free] = x
        ge = G[:, f.idx]
        dg = (ge @ f.rule.D.T) / f.h[None, :, None]
        kin = np.sum(f.wq * f.p * dg * dg, axis=(1, 2))
        g2 = G * G
        pot = g2 @ f.qd - t * (g2 @ self.bdiag)
        bnd = g2 @ f.bd
        wt = g2 @ f.rd
        pabs = np.sum(np.abs(f.wq * (f.q[None] - t[:, None, None] * self.b[None])) * ge * ge, axis=(1, 2))
        return _ratios(kin, pot, bnd, wt, pabs)

    def along(self, t: np.ndarray) -> FamilyMembers:
        """The members at ``t``, indexed 0..len(t)-1 as a :class:`FormStack`'s."""
        return FamilyMembers(self, np.asarray(t, float))


class FamilyMembers:
    """A :class:`FormFamily`'s members at given t, seen member by member (index j)
    the way :class:`FormStack` is: what a continued sweep along the members needs."""

    def __init__(self, family: FormFamily, t: np.ndarray) -> None:
        self.family, self.t = family, t
        self.free = family.form.free

    @property
    def unknowns(self) -> int:
        return self.family.unknowns

    def mass_at(self, j: int) -> np.ndarray:
        return self.family.mass

    def factor_at(self, j: int, shift: float):
        return self.family.factor(float(self.t[j]), shift)

    def member_at(self, j: int) -> Form:
        return self.family.member(float(self.t[j]))

    def quotients(self, rows: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.family.quotients(self.t[rows], x)

    def coarsened(self, x: np.ndarray, degree: int) -> np.ndarray:
        return self.family.form.coarsened(x, degree)

    def grading(self, rows: np.ndarray) -> np.ndarray:
        return np.full(np.size(rows), self.family.form.mesh.grading())


class FormStack:
    """Forms of one structure -- the same number of elements E >= 2, degree and ends --
    each on a mesh of its own (``edges`` (S, E + 1)), coefficients ``p``, ``q``, ``r``
    stacked on :func:`element_nodes` (S, E, N+1) or scalars: one problem at many sizes,
    each on the mesh a single solve there would use.  Assembly, Rayleigh quotients and
    coarsening run for the whole stack at once (as :class:`Form`, term by term);
    member j is factored alone (LAPACK banded Cholesky)."""

    def __init__(self, edges: np.ndarray, order: int, p, q, r, left: End = NATURAL, right: End = NATURAL):
        edges = np.asarray(edges, float)
        h = 0.5 * np.diff(edges, axis=1)
        if edges.ndim != 2 or edges.shape[1] < 3 or not (h > 0).all() or not np.isfinite(edges).all():
            raise ValueError("stacked mesh edges must be (S, E + 1), E >= 2, finite and strictly increasing")
        S, E, N = edges.shape[0], edges.shape[1] - 1, order
        R = rule(N)
        shape = (S, E, N + 1)
        self.edges, self.order, self.left, self.right = edges, N, left, right
        self.p, self.q, self.r = _on_nodes("p", p, shape), _on_nodes("q", q, shape), _on_nodes("r", r, shape)
        self.h = h
        self.idx = _node_index(E, N)
        n = E * N + 1
        self.n = n
        self.wq = R.w * h[:, :, None]
        # the blocks' sub-diagonal and diagonal entries (_block_band) for every element
        # at once: (w p / h) at the nodes times the products D_ki D_kj, scattered to the
        # members' banded storage of the free nodes (flat)
        W_sub, W_diag = _block_band(N)
        start, stop = (1 if left.dirichlet else 0), n - (1 if right.dirichlet else 0)
        self.free = np.arange(start, stop)
        self._ab = np.zeros((S, (N + 1) * (stop - start)))  # flat, the main diagonal (the first row) 0
        if np.ndim(p) == 0:  # a constant p: the unit block's entries scaled by p / h, one product
            ph = float(p) / h
            self._ab[:] = ph @ _unit_band(E, N, start, stop)
            kin = ph.reshape(S * E, 1) * (R.w @ W_diag)[None, :]
        else:
            take, put = _free_band_gather(E, N, start, stop)
            c = (R.w * self.p / h[:, :, None]).reshape(S * E, N + 1)
            self._ab[:, put] = (c @ W_sub).reshape(S, -1)[:, take]
            kin = c @ W_diag
        wqq = self.wq * self.q
        self.qd, self.qabs, self.rd = _assembled(np.stack((wqq, np.abs(wqq), self.wq * self.r)), N)
        self.bd = np.zeros(n)
        self.bd[0] += left.robin
        self.bd[-1] += right.robin
        self._kin = _assembled(kin.reshape(shape), N)
        self._diag = (self._kin + self.qd + self.bd)[:, start:stop]
        self.mass = self.rd[:, start:stop]

    def with_potential(self, q) -> FormStack:
        """The stack with the potential ``q`` instead (stiffness, weight and meshes shared)."""
        new = copy.copy(self)
        new.q = _on_nodes("q", q, self.p.shape)
        wqq = self.wq * new.q
        new.qd, new.qabs = _assembled(np.stack((wqq, np.abs(wqq))), self.order)
        new._diag = (self._kin + new.qd + self.bd)[:, self.free]
        return new

    @property
    def unknowns(self) -> int:
        return int(self.free.size)

    def __len__(self) -> int:
        return self.edges.shape[0]

    def mass_at(self, j: int) -> np.ndarray:
        return self.mass[j]

    def banded_at(self, j: int, shift: float = 0.0) -> np.ndarray:
        """Member j's a - shift m in LAPACK lower banded storage (as :meth:`Form.banded`)."""
        m = self.free.size
        ab = self._ab[j].copy()
        ab[:m] = self._diag[j] - shift * self.mass[j]
        return ab.reshape(self.order + 1, m)

    def factor_at(self, j: int, shift: float):
        """r -> (a_j - shift m_j)^-1 r, or None when ``shift`` is not below member j's
        lowest eigenvalue (its Cholesky factor does not exist)."""
        return _banded_solver(self.banded_at(j, shift))

    def nodes_at(self, j: int) -> np.ndarray:
        """Member j's node coordinates (all n, ascending)."""
        out = np.empty(self.n)
        out[self.idx] = element_nodes(self.edges[j], self.order)
        return out

    def carried(self, j: int, x: np.ndarray, other: FormStack, k: int) -> np.ndarray:
        """Member j's vector ``x`` (free unknowns) as free unknowns of ``other``'s member k:
        its interpolant at that member's nodes (:func:`interpolant_at`)."""
        g = np.zeros(self.n)
        g[self.free] = x
        return interpolant_at(self.edges[j], self.order, g, other.nodes_at(k))[other.free]

    def member_at(self, j: int) -> Form:
        return Form(Mesh(self.edges[j], self.order), self.p[j], self.q[j], self.r[j], self.left, self.right)

    def full(self, x: np.ndarray) -> np.ndarray:
        """Rows of free unknowns as full nodal vectors (:meth:`Form.full`)."""
        G = np.zeros((x.shape[0], self.n))
        G[:, self.free] = x
        return G

    def quotients(self, rows: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rayleigh quotients and the sizes of their terms of members ``rows`` for the
        vectors ``x`` (one row of free unknowns each)."""
        return _ratios(*_terms(self.full(x), self.idx, rule(self.order).D, self.h[rows], self.wq[rows], self.p[rows],
                               self.qd[rows], self.qabs[rows], self.bd, self.rd[rows]))

    def tails(self, x: np.ndarray) -> np.ndarray:
        """Per row of ``x`` (free unknowns) the largest over the elements of
        :meth:`Form.tails` (the two highest Legendre coefficients relative to max |g|)."""
        G = self.full(x)
        c = G[:, self.idx] @ rule(self.order).to_legendre.T
        top = np.max(np.abs(G), axis=1)
        return np.max(np.abs(c[:, :, -2:]), axis=(1, 2)) / np.where(top > 0, top, 1.0)

    def coarsened(self, x: np.ndarray, degree: int) -> np.ndarray:
        return _coarsened(x, self.n, self.free, self.idx, self.order, degree)

    def grading(self, rows: np.ndarray) -> np.ndarray:
        """Each member's domain length over its smallest element."""
        return _grading(self.edges[rows], self.h[rows])


@dataclass(frozen=True)
class Eigen:
    """The lowest eigenpair of a form: ``value`` (the Rayleigh quotient),
    ``scale`` (the size of its terms), ``vector`` (full nodal values, max |g| = 1,
    sign so that its largest entry is positive), ``others`` (the next
    eigenvalues, from the eigensolver: accurate enough for a gap), ``unknowns``."""

    value: float
    scale: float
    vector: np.ndarray
    others: tuple[float, ...]
    unknowns: int

    @property
    def gap(self) -> float:
        return (self.others[0] - self.value) if self.others else math.inf


def _normalise(g: np.ndarray) -> np.ndarray:
    k = int(np.argmax(np.abs(g)))
    return g / g[k]


def _lower_bound(form: Form) -> tuple[float, float]:
    """A first shift below the lowest eigenvalue and the problem's eigenvalue
    scale: the smallest ratio of (potential + boundary) to weight on the nodes
    (the lowest eigenvalue is above it when no Robin term pumps: the kinetic part
    is >= 0), less half the distance to the Rayleigh quotient of a constant
    vector (an upper bound).  The margin is relative to the problem's own
    eigenvalues: an absolute margin would squeeze tiny eigenvalues together in
    the shifted pencil and cost the eigenvector its accuracy.  A failed Cholesky
    below widens it."""
    f = form.free
    num = (form.qd + form.bd)[f]
    den = form.rd[f]
    ok = den > 0
    ratio = num[ok] / den[ok]
    lo = float(np.min(ratio)) if ratio.size else 0.0
    up, _ = form.quotient(form.full(np.ones(f.size)))
    margin = 0.5 * max(up - lo, abs(lo) * 1e-3, 1e-300)
    return lo - margin, margin


def lowest(form: Form, k: int = 2, polish: bool = True) -> Eigen:
    """The lowest eigenvalue of a(g,v) = mu m(g,v), with its eigenvector and the
    next ``k - 1`` eigenvalues (fewer when there are fewer unknowns)."""
    n = form.unknowns
    if n < 1:
        raise ConvergenceError("the discretised problem has no unknowns")
    k = max(1, min(k, n))
    if n <= DENSE_MAX:
        return _lowest_dense(form, k, polish)
    try:
        return _lowest_banded(form, k, budget=DENSE_STEPS_1000 * (n / 1000) ** 2 if n <= DENSE_FALLBACK_MAX else None)
    except ConvergenceError:
        if n > DENSE_FALLBACK_MAX:
            raise
        return _lowest_dense(form, k, polish)  # clustered lowest eigenvalues (a continuum's edge): all at once


def _lowest_dense(form: Form, k: int, polish: bool) -> Eigen:
    import scipy.linalg as sla

    n = form.unknowns
    M = form.mass()
    s0, margin = _lower_bound(form)
    for _ in range(80):
        B = form.dense(s0)
        try:
            vals, vecs = sla.eigh(np.diag(M), B, subset_by_index=[n - k, n - 1], check_finite=False)
            break
        except np.linalg.LinAlgError:  # s0 was not below the lowest eigenvalue
            margin *= 4.0
            s0 -= margin
    else:
        raise ConvergenceError("could not bracket the lowest eigenvalue (no shift below it was found)")
    nu = vals[::-1]  # largest first: nu = 1/(mu - s0)
    if not nu[0] > 0:
        raise ConvergenceError("the discretised eigenproblem has no finite lowest eigenvalue")
    mus = s0 + 1.0 / nu
    g = form.full(vecs[:, -1])
    value, scale = form.quotient(g)
    if polish:
        g, value, scale = _polish(form, g, value, float(mus[0]), scale)
    others = tuple(float(m) for m in mus[1:]) if nu.size > 1 else ()
    return Eigen(value, scale, _normalise(g), tuple(max(o, value) for o in others), n)


def _polish(form: Form, g: np.ndarray, value: float, mu0: float, scale: float, steps: int = 2):
    """Inverse iteration with a shift just below the lowest eigenvalue (its
    Cholesky succeeds only there), from the eigensolver's vector: removes what
    that vector's rounding left (graded meshes)."""
    import scipy.linalg as sla

    M = form.mass()
    f = form.free
    delta = max(4.0 * abs(value - mu0), 64 * EPS * scale)
    for _ in range(steps):
        try:
            c = sla.cho_factor(form.dense(value - delta), lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            delta *= 8.0
            continue
        y = sla.cho_solve(c, M * g[f], check_finite=False)
        h = form.full(y / math.sqrt(float(y @ (M * y))))
        v, sc = form.quotient(h)
        if not v <= value + 8 * EPS * scale:  # not an improvement: keep what we had
            break
        g, value, scale = h, v, sc
    return g, value, scale


def _lowest_banded(form: Form, k: int, block: int = 3, maxit: int = 500, budget: float | None = None) -> Eigen:
    """Banded Cholesky factors as an oracle and as a solver.  The Cholesky of
    a - s m succeeds exactly when s lies below the lowest eigenvalue, so
    bisection brackets it (to 1e-4 of its scale); block inverse iteration with
    Rayleigh-Ritz from the shift just below then converges at the rate
    (mu_1 - s)/(mu_2 - s).  ``budget``: ConvergenceError as soon as the rate over
    the last 10 steps says the iteration would not settle within that many steps
    (the caller has a cheaper way, DENSE_STEPS_1000)."""
    import scipy.linalg as sla

    n = form.unknowns
    M = form.mass()
    f = form.free
    m = min(max(block, k), n)

    def chol(shift):
        try:
            return sla.cholesky_banded(form.banded(shift), lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            return None

    lo, margin = _lower_bound(form)
    c_lo = chol(lo)
    for _ in range(80):
        if c_lo is not None:
            break
        margin *= 4.0
        lo -= margin
        c_lo = chol(lo)
    if c_lo is None:
        raise ConvergenceError("could not bracket the lowest eigenvalue (no shift below it was found)")
    hi, _ = form.quotient(form.full(np.ones(n)))  # any vector's quotient is above the lowest eigenvalue
    floor = 1e-12 * max(hi - lo, 1e-300)
    # to 1e-4 of the eigenvalue itself: inverse iteration then contracts fast
    lo, c_lo, hi = _bisect_shift(chol, lo, c_lo, hi, lambda lo, hi: hi - lo <= 1e-4 * abs(hi) + floor)
    x = form.mesh.nodes()[f]
    t = (x - x.min()) / max(float(np.ptp(x)), 1e-300) * 2.0 - 1.0
    X = np.stack([t**j for j in range(m)], axis=1)
    X[:, 0] = 1.0
    sq = np.sqrt(M)
    prev, last_change = math.inf, math.inf
    best = None
    since = 0
    ritz = np.zeros(m)
    changes: list[float] = []
    for _it in range(maxit):
        Y = sla.cho_solve_banded((c_lo, True), M[:, None] * X, check_finite=False)
        # an M-orthonormal basis of the block (QR of M^1/2 Y), then Rayleigh-Ritz with a itself
        _, Rq = np.linalg.qr(sq[:, None] * Y)
        Q = sla.solve_triangular(Rq, Y.T, trans="T", check_finite=False).T
        Af = form.full(Q)
        AQ = np.stack([_apply(form, Af[:, j]) for j in range(Q.shape[1])], axis=1)[f]
        T = Q.T @ AQ
        S = Q.T @ (M[:, None] * Q)
        ritz, Z = sla.eigh(0.5 * (T + T.T), 0.5 * (S + S.T), check_finite=False)
        X = Q @ Z
        g = form.full(X[:, 0])
        value, scale = form.quotient(g)
        improved = best is None or value < best[0] - 16 * EPS * scale
        if best is None or value < best[0]:
            best = (value, scale, g)
        since = 0 if improved else since + 1
        change = abs(value - prev)
        prev = value
        if change <= 16 * EPS * scale:
            break
        if since >= 8 and change >= 0.5 * last_change:
            break  # no longer improving: settled at the rounding level (a strongly graded mesh)
        last_change = change
        changes.append(change)
        if budget is not None and since == 0 and len(changes) > 20 and changes[-11] > 0:
            # still improving, slowly (a rate >= 1 is noise at the rounding level, which the
            # rule above ends)
            rate = (change / changes[-11]) ** 0.1
            if 0 < rate < 1 and len(changes) + math.log(16 * EPS * scale / change) / math.log(rate) > budget:
                raise ConvergenceError(f"banded inverse iteration would not settle within {budget:.0f} steps "
                                       f"({n} unknowns; rate {rate:.3g} a step)")
        # move the shift up towards the lowest eigenvalue, keeping it below (a
        # failed Cholesky says the trial was above): half the Ritz gap under the
        # lowest Ritz value, so the iteration contracts by ~1/3 a step
        gap = (ritz[1] - ritz[0]) if ritz.size > 1 else abs(value - lo)
        trial = min(value, float(ritz[0])) - 0.5 * max(gap, 4.0 * change, 64 * EPS * scale)
        if trial > lo:
            c = chol(trial)
            if c is not None:
                lo, c_lo = trial, c
    else:
        raise ConvergenceError(f"banded inverse iteration did not settle ({n} unknowns)")
    value, scale, g = best
    others = tuple(float(v) for v in ritz[1:k])
    return Eigen(value, scale, _normalise(g), tuple(max(o, value) for o in others), n)


def _bisect_shift(chol, lo: float, c_lo, hi: float, done) -> tuple:
    """Bisect [lo, hi] around the lowest eigenvalue with the Cholesky oracle
    (``chol(s)`` is a factor when s is below it, else None) until ``done(lo, hi)``;
    returns (lo, its factor, hi)."""
    for _ in range(200):
        if done(lo, hi):
            break
        mid = 0.5 * (lo + hi)
        c = chol(mid)
        if c is None:
            hi = mid
        else:
            lo, c_lo = mid, c
    return lo, c_lo, hi


def _apply(form: Form, g: np.ndarray) -> np.ndarray:
    """a g (matrix-free, element by element) for a full nodal vector g."""
    ge = g[form.idx]
    out = _assembled(np.einsum("eij,ej->ei", form.Ke, ge), form.mesh.order)
    return out + (form.qd + form.bd) * g


def nodeless(g: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether g (max |g| = 1) has no sign change beyond ``tol`` of its maximum:
    the ground state of a Sturm-Liouville problem has no interior zero."""
    return bool(np.all(g >= -tol) or np.all(g <= tol))


def ground(form: Form, eig: Eigen, margin: float) -> bool:
    """Whether ``eig`` is the lowest eigenpair of ``form``: its vector has no
    interior zero (:func:`nodeless`), or, where rounding in a weakly bound mode's
    long tail crosses zero beyond that test's 1e-6 (the eigenvector's error grows as
    1/gap), the Cholesky factor of a - (value - margin) m exists, so no eigenvalue
    lies below value - margin and the Rayleigh quotient ``eig.value`` is within
    ``margin`` of the lowest (a Sturm count of zero, independent of the vector)."""
    return nodeless(eig.vector) or _factor(form, eig.value - margin) is not None


def lowest_standard(form: Form) -> Eigen:
    """The lowest eigenpair through the standard symmetric form M^-1/2 a M^-1/2
    (LAPACK dsyevr, the lowest eigenvalue only) -- the fast path for meshes without
    strongly graded elements and with a positive weight at every free node; the
    eigenvalue is the vector's Rayleigh quotient, as always."""
    lapack = _lapack()

    M = form.mass()
    if not np.all(M > 0):
        return lowest(form, k=1, polish=False)
    s = 1.0 / np.sqrt(M)
    B = form.dense() * s[:, None] * s[None, :]
    w, z, _, _, info = lapack.dsyevr(B, compute_v=1, range="I", il=1, iu=1, abstol=0.0)
    if info != 0 or not np.isfinite(w[0]):
        return lowest(form, k=1, polish=False)
    g = form.full(s * z[:, 0])
    value, scale = form.quotient(g)
    return Eigen(value, scale, _normalise(g), (), form.unknowns)


def lowest_near(form: Form, mu0: float, start: np.ndarray | None = None, steps: int = 4,
                delta: float | None = None) -> Eigen:
    """The lowest eigenpair by inverse iteration with the shift s = mu0 - delta just
    below a close estimate ``mu0`` (default delta = 1e-6 |mu0|; banded Cholesky,
    :func:`_factor`): the factor of a - s m exists only when s is below the lowest
    eigenvalue, and the iteration then contracts by (mu_1 - s)/(mu_2 - s) a step.
    Falls back to :func:`lowest` when the shift is not below it."""
    M = form.mass()
    s = mu0 - (1e-6 * abs(mu0) if delta is None else delta)
    solve = _factor(form, s)
    if solve is None:
        return lowest(form, k=1, polish=False)
    x = np.ones(form.unknowns) if start is None else start
    for _ in range(steps):
        x = solve(M * x)
        if not np.all(np.isfinite(x)):
            return lowest(form, k=1, polish=False)
        x = x / np.max(np.abs(x))
    g = form.full(x)
    value, scale = form.quotient(g)
    if not value >= s:  # below the shift: not the lowest eigenpair (cannot happen for an SPD shift)
        return lowest(form, k=1, polish=False)
    return Eigen(value, scale, _normalise(g), (), form.unknowns)


def _banded_solver(ab: np.ndarray):
    """r -> A^-1 r from the LAPACK banded Cholesky factor of A (lower banded storage
    ``ab``), or None when A is not positive definite."""
    lapack = _lapack()

    cb, info = lapack.dpbtrf(ab, lower=1)
    if info != 0:
        return None
    return lambda r: lapack.dpbtrs(cb, r, lower=1)[0]


def _factor(form: Form, shift: float):
    """A solver r -> (a - shift m)^-1 r from its Cholesky factor (LAPACK banded,
    bandwidth the degree, or dense for a single element), or None when the factor
    does not exist (``shift`` is not below the lowest eigenvalue)."""
    lapack = _lapack()

    if form.mesh.elements < 2:
        c, info = lapack.dpotrf(form.dense(shift), lower=1)
        if info != 0:
            return None
        return lambda r: lapack.dpotrs(c, r, lower=1)[0]
    return _banded_solver(form.banded(shift))


def shift_below(last: float, before: float | None, scale: float) -> float:
    """A shift for the next member of a family continued along a parameter: below the
    last lowest eigenvalue and its linear extrapolation from the one ``before`` (if
    any), by twice the last change or 1e-3 of the terms' size ``scale``, whichever is
    more (a Cholesky factor at it then tells whether it is below the next one)."""
    step = abs(last - before) if before is not None else 0.0
    pred = 2.0 * last - before if before is not None else last
    return min(pred, last) - max(2.0 * step, 1e-3 * scale)


SETTLE_ULPS = 16.0
"""Inverse iteration stops when the Wielandt estimate changes by less than this many
eps of the quotient's terms."""


def inverse_iteration(solve, M: np.ndarray, x: np.ndarray, below: float, settle: float | None,
                      maxit: int = 40) -> tuple[float, np.ndarray] | None:
    """x <- (a - below m)^-1 m x (``solve``, ``M`` the diagonal weight) until the
    Wielandt estimate below + (x.Mx)/(x.My) of the lowest eigenvalue changes by at
    most ``settle``: (that estimate, the last vector), or None when it does not settle
    in ``maxit`` steps or a step is not finite.  ``settle`` None: exactly ``maxit``
    steps, and the last estimate (an upper bound of the lowest eigenvalue)."""
    prev = est = math.inf
    for _ in range(maxit):
        mx = M * x
        y = solve(mx)
        my = float(mx.dot(y))
        if not 0.0 < my < math.inf:  # also NaN
            return None
        est = below + float(mx.dot(x)) / my
        x = y * (1.0 / math.sqrt(my))  # bounded: M-norm about (sigma - shift)^-1/2
        if settle is not None and abs(est - prev) <= settle:
            return est, x
        prev = est
    return (est, x) if settle is None else None


def lowest_continued(form: Form, below: float, start: np.ndarray, maxit: int = 40,
                     scale: float | None = None, loose: bool = False) -> Eigen | None:
    """The lowest eigenpair by inverse iteration from a neighbouring problem's
    vector ``start`` (free unknowns) with the shift ``below``, a value under the
    lowest eigenvalue (the Cholesky factor exists only then: if it does not, None).
    The iteration (:func:`inverse_iteration`) stops when the Wielandt estimate
    settles to SETTLE_ULPS eps of ``scale`` (the size of the quotient's terms;
    default: those of the start vector's quotient), and the eigenvalue returned is
    the final vector's Rayleigh quotient; None if it does not settle in ``maxit``
    steps (the caller then uses :func:`lowest`).  ``loose``: settle to LOOSE of the
    terms' size instead, for a pair that is then :func:`polished`."""
    solve = _factor(form, below)
    if solve is None:
        return None
    x = np.array(start, float)
    if scale is None:
        scale = form.quotient(form.full(x))[1]
    got = inverse_iteration(solve, form.mass(), x, below, (LOOSE if loose else SETTLE_ULPS * EPS) * scale, maxit)
    if got is None:
        return None
    g = form.full(got[1])
    value, sc = form.quotient(g)
    if not value >= below:
        return None
    return Eigen(value, sc, _normalise(g), (), form.unknowns)


LOOSE = 1e-8
POLISH_GAP = 1e-6
"""An iteration whose pair is then polished settles only to LOOSE (relative); the
polishing step starts POLISH_GAP (relative) below the value (:func:`polished`)."""


def polish_gap(value, scale):
    """How far below an eigenvalue a polishing step is shifted: POLISH_GAP of it, or
    1e-9 of the quotient's terms when it is near 0 (arrays: each)."""
    return np.maximum(POLISH_GAP * np.abs(value), 1e-9 * scale)


def polished(form: Form, eig: Eigen) -> Eigen | None:
    """``eig`` after one inverse step from just below its value (:func:`polish_gap`).
    A shift that close makes the vector as accurate as the assembled matrix allows:
    from an eigensolver's vector, or one iterated from a shift far below, up to ~1e-13
    (relative, strongly graded meshes) is left in the quotient, which a coarse
    interpolant's quotient (pencil.coarse_difference) would not see.  None when the
    factor does not exist: then ``eig`` is not within that gap of the lowest
    eigenvalue."""
    solve = _factor(form, eig.value - polish_gap(eig.value, eig.scale))
    if solve is None:
        return None
    y = solve(form.mass() * eig.vector[form.free])
    if not np.all(np.isfinite(y)):
        return None
    g = form.full(y)
    value, scale = form.quotient(g)
    return Eigen(value, scale, _normalise(g), eig.others, form.unknowns)


def lowest_polished(form: Form) -> Eigen:
    """:func:`lowest_standard`, polished (:func:`polished`); ConvergenceError when the
    eigensolver's pair is not within the polishing gap of the lowest eigenvalue."""
    eig = lowest_standard(form)
    got = polished(form, eig)
    if got is None:
        raise ConvergenceError("the eigensolver's lowest eigenpair could not be polished")
    return got


NEAR_FIRST = 1e-4
""":func:`lowest_bracketed` near 0 tries the shift this fraction of ``near_zero`` first."""


def lowest_bracketed(form: Form, near_zero: float | None = None) -> Eigen:
    """The lowest eigenpair without an eigensolver, for an eigenvalue of any sign:
    the Cholesky oracle (a factor of a - s m exists only for s below the lowest
    eigenvalue) bisects between a lower bound (:func:`_lower_bound`) and the Rayleigh
    quotient of the constant vector until the bracket is 2 % of the eigenvalue's size,
    then inverse iteration from the shift below runs until the Wielandt estimate
    settles (:func:`lowest_continued`; the contraction is then at most ~0.02 of the
    gap).  The result is certified and polished: one inverse step from a factor just
    below it (:func:`polished`) must exist, so it is within that gap of the lowest
    eigenvalue.  Otherwise, and when the bound fails, :func:`lowest_polished`.
    ``near_zero``: the eigenvalue is expected within this fraction of the quotient's
    terms from 0 (a Newton start close to its root); inverse iteration from NEAR_FIRST
    of that below 0, then from that far below, is tried first, without bisection (the
    factor proves the shift below the lowest eigenvalue; the nearer shift contracts
    faster: 4 steps instead of 9-15 on the glass-bead loci)."""
    hi, scale = form.quotient(form.full(np.ones(form.unknowns)))
    floor = 1e-3 * scale

    def certified(shift: float) -> Eigen | None:  # from a shift below it, and a factor just below the result
        eig = lowest_continued(form, shift, np.ones(form.unknowns), maxit=60, scale=scale)
        if eig is None:
            return None
        return polished(form, eig)  # its factor just below the result is the certificate

    if near_zero is not None:
        for frac in (NEAR_FIRST * near_zero, near_zero):
            eig = certified(-frac * scale)
            if eig is not None:
                return eig
    lo, _ = _lower_bound(form)
    if _factor(form, lo) is None or not hi > lo:
        return lowest_polished(form)
    lo, _, hi = _bisect_shift(lambda s: _factor(form, s), lo, None, hi,
                              lambda lo, hi: hi - lo <= 0.02 * max(abs(hi), floor))
    eig = certified(lo)
    return eig if eig is not None else lowest_polished(form)


WIELANDT_FIRST = 3
"""Inverse-iteration steps at shift 0 before :func:`lowest_inverse` guesses its shift."""
SHIFT_FRACTION = 0.85
""":func:`lowest_inverse` tries the shift this fraction of the first upper bound."""


def lowest_inverse(form: Form, upper: float, tol_bracket: float = 0.1, maxit: int = 40) -> Eigen:
    """The lowest eigenpair of a positive definite pencil by shifted inverse
    iteration, without an eigensolver.  The Cholesky factor of a - s m exists only
    for s below the lowest eigenvalue mu_1.  A few steps at s = 0 give the Wielandt
    estimate w >= mu_1; the shift SHIFT_FRACTION w is tried, and if its factor does
    not exist, bisection between 0 and min(``upper``, w) (``upper``: any value above
    mu_1) brackets mu_1 to ``tol_bracket`` of itself.  From the shift below, the
    iteration contracts by (mu_1 - s)/(mu_2 - s) a step until the Wielandt estimate
    settles to LOOSE of w, and one step from POLISH_GAP below that estimate (a factor
    that exists: still below mu_1) contracts by ~POLISH_GAP more.  Falls back to
    :func:`lowest_polished` when the pencil is not positive definite or the
    iteration does not settle."""
    lapack = _lapack()

    M = form.mass()
    single = form.mesh.elements < 2
    A = form.dense() if single else form.banded()
    idx = np.diag_indices(A.shape[0]) if single else 0  # the diagonal: banded storage's first row
    diag = A[idx].copy()
    factor, solve = (lapack.dpotrf, lapack.dpotrs) if single else (lapack.dpbtrf, lapack.dpbtrs)

    def chol(s):
        A[idx] = diag - s * M
        c, info = factor(A, lower=1)
        return c if info == 0 else None

    def solver(c):
        return lambda r: solve(c, r, lower=1)[0]

    c0 = chol(0.0)
    if c0 is None or not upper > 0:
        return lowest_polished(form)
    first = inverse_iteration(solver(c0), M, np.ones(form.unknowns), 0.0, None, WIELANDT_FIRST)
    if first is None:
        return lowest_polished(form)
    w, x = first
    lo, c_lo = SHIFT_FRACTION * w, chol(SHIFT_FRACTION * w)
    if c_lo is None:
        lo, c_lo, hi = 0.0, c0, min(upper, w)
        lo, c_lo, hi = _bisect_shift(chol, lo, c_lo, hi, lambda lo, hi: hi - lo <= tol_bracket * hi)
    # to LOOSE, then one step from just below the estimate: a shift that close makes the
    # vector as accurate as the assembled matrix allows (on strongly graded meshes the
    # settled vector of a shift 0.15 mu_1 below left ~1e-13 in the quotient: measured)
    got = inverse_iteration(solver(c_lo), M, x, lo, LOOSE * w, maxit)
    if got is None:
        return lowest_polished(form)
    est, x = got
    c = chol(est - polish_gap(est, w))
    if c is None:  # the estimate was not within POLISH_GAP: settle with the first shift
        got = inverse_iteration(solver(c_lo), M, x, lo, SETTLE_ULPS * EPS * w, maxit)
        if got is None:
            return lowest_polished(form)
        x = got[1]
    else:
        x = solve(c, M * x, lower=1)[0]
    g = form.full(x)
    value, scale = form.quotient(g)
    if not value >= lo:
        return lowest_polished(form)
    return Eigen(value, scale, _normalise(g), (), form.unknowns)
