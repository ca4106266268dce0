"""Fields mu(x) from text: a whitelisted expression, or a CSV profile.

Expressions are tokenised and parsed here by recursive descent into a small
tree, then evaluated with numpy; Python's ``eval`` is never used, so nothing
outside the grammar below can run.

    expr   := term (("+" | "-") term)*
    term   := unary (("*" | "/") unary)*
    unary  := ("+" | "-") unary | power
    power  := atom (("^" | "**") unary)?          (right-associative: -x^2 = -(x^2))
    atom   := number | name | func "(" expr ("," expr)* ")" | "(" expr ")"

Names: the coordinate ``x`` (``r`` and ``z`` are accepted as aliases), ``pi``,
and parameters (any other identifier of letters, digits and ``_``, starting
with a letter).  Functions: abs sqrt exp log sin cos tanh (one argument),
min max (two or more).  Kinks of ``abs``, ``min`` and ``max`` inside the domain
are located (sign change of the argument, refined by bisection) and handed to
the solver as breakpoints, which keeps its convergence spectral.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

MAX_LENGTH = 1000
MAX_DEPTH = 60
"""Nesting levels of a field expression: the whole, and each parenthesis, function
argument, sign or exponent within it (59 nested parentheses are accepted)."""
COORDINATES = ("x", "r", "z")
FUNCTIONS_1 = {"abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "log": np.log, "sin": np.sin, "cos": np.cos,
               "tanh": np.tanh}
FUNCTIONS_N = {"min": np.minimum, "max": np.maximum}
CONSTANTS = {"pi": math.pi}
_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z][A-Za-z0-9_]*)"
                    r"|(?P<op>\*\*|[-+*/^(),]))")
ALLOWED = "numbers, x, pi, parameters, + - * / ^ **, parentheses, abs sqrt exp log sin cos tanh min max"


def _tokens(text: str) -> list[tuple[str, str, int]]:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            bad = text[pos:].lstrip()[:1]
            where = len(text) - len(text[pos:].lstrip())
            raise InputError(f"field expression: unexpected {bad!r} at position {where + 1}; allowed: {ALLOWED}")
        kind = str(m.lastgroup)
        out.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, text: str):
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else ("end", "", -1)

    def take(self, value=None):
        t = self.peek()
        if value is not None and t[1] != value:
            got = "the end" if t[0] == "end" else repr(t[1])
            raise InputError(f"field expression: expected {value!r}, got {got}"
                             + (f" at position {t[2] + 1}" if t[2] >= 0 else ""))
        self.i += 1
        return t

    def enter(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise InputError(f"field expression is nested too deeply; allowed: at most {MAX_DEPTH} levels")

    def parse(self):
        if not self.toks:
            raise InputError("field expression is empty")
        node = self.expr()
        t = self.peek()
        if t[0] != "end":
            raise InputError(f"field expression: unexpected {t[1]!r} at position {t[2] + 1}")
        return node

    def expr(self):
        self.enter()
        node = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            node = (op, node, self.term())
        self.depth -= 1
        return node

    def term(self):
        node = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            node = (op, node, self.unary())
        return node

    def unary(self):
        if self.peek()[1] in ("+", "-"):
            self.enter()
            op = self.take()[1]
            node = self.unary()
            self.depth -= 1
            return ("neg", node) if op == "-" else node
        return self.power()

    def power(self):
        node = self.atom()
        if self.peek()[1] in ("^", "**"):
            self.take()
            self.enter()
            node = ("^", node, self.unary())
            self.depth -= 1
        return node

    def atom(self):
        kind, val, pos = self.take()
        if kind == "num":
            v = float(val)
            if not math.isfinite(v):
                raise InputError(f"field expression: the number {val} is out of range; allowed: finite numbers")
            return ("num", v)
        if kind == "name":
            if val in FUNCTIONS_1 or val in FUNCTIONS_N:
                self.take("(")
                args = [self.expr()]
                while self.peek()[1] == ",":
                    self.take()
                    args.append(self.expr())
                self.take(")")
                if val in FUNCTIONS_1 and len(args) != 1:
                    raise InputError(f"field expression: {val}() takes one argument, got {len(args)}")
                if val in FUNCTIONS_N and len(args) < 2:
                    raise InputError(f"field expression: {val}() takes two or more arguments")
                return ("call", val, tuple(args))
            if self.peek()[1] == "(":
                raise InputError(f"field expression: {val}() is not an allowed function; allowed: "
                                 f"{' '.join([*FUNCTIONS_1, *FUNCTIONS_N])}")
            if val in CONSTANTS:
                return ("num", CONSTANTS[val])
            return ("var", val) if val in COORDINATES else ("par", val)
        if val == "(":  # one level a parenthesis (its expr() enters it)
            node = self.expr()
            self.take(")")
            return node
        if kind == "end":
            raise InputError("field expression ends too early (an operand is missing)")
        raise InputError(f"field expression: unexpected {val!r} at position {pos + 1}")


def _names(node, kind):
    if node[0] == kind:
        yield node[1]
    for child in node[1:]:
        if isinstance(child, tuple):
            if child and isinstance(child[0], tuple):  # argument list
                for c in child:
                    yield from _names(c, kind)
            else:
                yield from _names(child, kind)


def _eval(node, x, env):
    op = node[0]
    if op == "num":
        return node[1]
    if op == "var":
        return x
    if op == "par":
        return env[node[1]]
    if op == "neg":
        return -_eval(node[1], x, env)
    if op == "call":
        args = [_eval(a, x, env) for a in node[2]]
        if node[1] in FUNCTIONS_1:
            return FUNCTIONS_1[node[1]](args[0])
        out = args[0]
        for a in args[1:]:
            out = FUNCTIONS_N[node[1]](out, a)
        return out
    a, b = _eval(node[1], x, env), _eval(node[2], x, env)
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op == "/":
        return np.divide(a, b)
    return np.power(a, b)


def _kink_args(node):
    """Expressions whose zeros are points where the field is not smooth: the
    argument of abs, sqrt and log, a - b of min/max, the base of a power whose
    exponent is not a whole number, and a denominator (a pole)."""
    if node[0] == "call":
        if node[1] in ("abs", "sqrt", "log"):
            yield node[2][0]
        elif node[1] in FUNCTIONS_N:
            args = node[2]
            for i in range(len(args)):
                for j in range(i + 1, len(args)):
                    yield ("-", args[i], args[j])
        for a in node[2]:
            yield from _kink_args(a)
        return
    if node[0] == "^" and not (node[2][0] == "num" and float(node[2][1]).is_integer() and node[2][1] >= 0):
        yield node[1]
    if node[0] == "/":
        yield node[2]
    for child in node[1:]:
        if isinstance(child, tuple):
            yield from _kink_args(child)


@dataclass(frozen=True)
class Expression:
    """A parsed field expression mu(x; parameters)."""

    text: str
    tree: tuple
    parameters: tuple[str, ...]
    coordinate: str | None

    def __call__(self, x, **params) -> np.ndarray:
        missing = [p for p in self.parameters if p not in params]
        if missing:
            raise InputError(f"parameter {missing[0]!r} of the field has no value; give --param {missing[0]}=VALUE")
        x = np.asarray(x, float)
        with np.errstate(all="ignore"):
            v = np.asarray(_eval(self.tree, x, params), float)
        return np.broadcast_to(v, x.shape).astype(float) if v.shape != x.shape else v

    def kinks(self, domain: tuple[float, float], params: dict) -> tuple[float, ...]:
        """Points inside ``domain`` where abs/min/max switch branch, or the argument
        of sqrt/log or a fractional power's base crosses or touches zero (located by
        a sign change or a sampled zero, refined by bisection).  Zeros at the ends
        are not returned (they are not element boundaries: the mesh grades towards
        them where the field needs it)."""
        a, b = domain
        if math.isinf(b):
            grid = a + max(abs(a), 1.0) * np.concatenate([[0.0], np.geomspace(1e-9, 1e13, 20000)])
        else:
            grid = np.linspace(a, b, 20001)
        found = []
        with np.errstate(all="ignore"):
            for arg in _kink_args(self.tree):
                f = lambda t, arg=arg: np.asarray(_eval(arg, np.asarray(t, float), params), float) * np.ones_like(t)  # noqa: E731
                v = f(grid)
                s = np.sign(v)
                for k in np.nonzero((s[:-1] * s[1:] < 0) & np.isfinite(v[:-1]) & np.isfinite(v[1:]))[0]:
                    found.append(_bisect(f, float(grid[k]), float(grid[k + 1]), float(v[k])))
                av = np.abs(v)
                for k in np.nonzero(v[1:-1] == 0)[0] + 1:  # exact zero on a grid point
                    found.append(float(grid[k]))
                # a double zero (sqrt((x-3)^2)): a local minimum of |arg| that dips to ~0
                loc = np.nonzero((av[1:-1] < av[:-2]) & (av[1:-1] <= av[2:]) & np.isfinite(av[1:-1]))[0] + 1
                scale = float(np.nanmax(av[np.isfinite(av)])) if np.any(np.isfinite(av)) else 0.0
                for k in loc:
                    if av[k] <= 1e-6 * scale and (grid[k + 1] - grid[k - 1]) > 0:
                        found.append(_golden_zero(lambda t, f=f: abs(float(f(np.array([t]))[0])),
                                                  float(grid[k - 1]), float(grid[k + 1])))
        span = (b - a) if math.isfinite(b) else max(abs(a), 1.0)
        out: list[float] = []
        for p in sorted(found):
            if a + 1e-9 * span < p < b - 1e-9 * span and (not out or p - out[-1] > 1e-9 * span):
                out.append(p)
        return tuple(out)


def _bisect(f, lo: float, hi: float, flo: float) -> float:
    for _ in range(200):  # bisection to the last bit
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        fm = float(f(np.array([mid]))[0])
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _golden_zero(f, lo: float, hi: float) -> float:
    """The minimiser of a unimodal f >= 0 in [lo, hi] (golden section to the last bit)."""
    r = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = hi - r * (hi - lo), lo + r * (hi - lo)
    fc, fd = f(c), f(d)
    for _ in range(200):
        if hi - lo <= 4e-16 * max(abs(lo), abs(hi), 1e-300):
            break
        if fc <= fd:
            hi, d, fd = d, c, fc
            c = hi - r * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + r * (hi - lo)
            fd = f(d)
    return 0.5 * (lo + hi)


def parse_expression(text: str) -> Expression:
    """Parse ``text`` (see the module docstring); raises InputError on anything
    outside the grammar.

    >>> e = parse_expression("mu_w/(1 + x/23.5)")
    >>> e.parameters, float(e(0.0, mu_w=0.4))
    (('mu_w',), 0.4)
    """
    if not isinstance(text, str):
        raise InputError("field expression must be text")
    if len(text) > MAX_LENGTH:
        raise InputError(f"field expression is {len(text)} characters long; allowed: at most {MAX_LENGTH}")
    tree = _Parser(text).parse()
    params = tuple(dict.fromkeys(_names(tree, "par")))
    coords = set(_names(tree, "var"))
    if len(coords) > 1:
        raise InputError(f"field expression uses {' and '.join(sorted(coords))} together; allowed: one coordinate "
                         "(x, or its alias r or z)")
    return Expression(text, tree, params, coords.pop() if coords else None)


# ---------------------------------------------------------------------------
# CSV profiles

MAX_ROWS = 2000


@dataclass(frozen=True)
class Profile:
    """A sampled field mu(x): PCHIP (monotone piecewise-cubic Hermite)
    interpolation of the samples, which is C^1 and adds no extremum the data do
    not have, so it cannot invent a spot above mu_s.  Every sample is handed
    to the solver as an element boundary: each interval is one cubic, solved on
    its own spectral element, so the eigenproblem of the interpolated field
    converges spectrally.  The element count (<= MAX_ROWS - 1 intervals, more
    where the mode needs them) is bounded by the mesh's MAX_ELEMENTS, and the
    banded solver's cost grows linearly with it."""

    path: str
    x: np.ndarray
    mu: np.ndarray
    interpolant: Callable

    def __call__(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        return np.asarray(self.interpolant(x), float)

    @property
    def domain(self) -> tuple[float, float]:
        return float(self.x[0]), float(self.x[-1])

    def breakpoints(self, domain: tuple[float, float]) -> tuple[float, ...]:
        a, b = domain
        return tuple(float(v) for v in self.x[1:-1] if a < v < b)


def read_profile(path: str) -> Profile:
    """Read a CSV with columns ``x`` (or r, z) and ``mu`` (header row required,
    other columns ignored, ``#`` comment lines skipped).  Rejects a missing
    file or column, non-numeric or non-finite values, x not strictly
    increasing, and fewer than 3 rows."""
    import csv

    try:
        with open(path, newline="") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as e:
        raise InputError(f"field CSV {path!r} cannot be read: {e.strerror or e}") from None
    rows = list(csv.reader(lines))
    if not rows:
        raise InputError(f"field CSV {path!r} is empty; allowed: a header with x and mu, then >= 3 rows")
    head = [h.strip().lower() for h in rows[0]]
    xcol = next((head.index(c) for c in COORDINATES if c in head), None)
    if xcol is None or "mu" not in head:
        raise InputError(f"field CSV {path!r}: header {','.join(head)!r} lacks an x (or r, z) and a mu column")
    mcol = head.index("mu")
    xs, ms = [], []
    for k, row in enumerate(rows[1:], start=2):
        try:
            xv, mv = float(row[xcol]), float(row[mcol])
        except (ValueError, IndexError):
            cell = row[xcol] if len(row) > xcol and not _isnum(row[xcol]) else (row[mcol] if len(row) > mcol else "")
            raise InputError(f"field CSV {path!r} line {k}: {cell!r} is not a number; allowed: numeric x and mu") from None
        if not (math.isfinite(xv) and math.isfinite(mv)):
            raise InputError(f"field CSV {path!r} line {k}: x={xv!r}, mu={mv!r}; allowed: finite numbers")
        xs.append(xv)
        ms.append(mv)
    if not 3 <= len(xs) <= MAX_ROWS:
        raise InputError(f"field CSV {path!r} has {len(xs)} data row(s); allowed: 3 to {MAX_ROWS} "
                         "(bin a denser profile: each interval is one element of the solver)")
    x, mu = np.array(xs), np.array(ms)
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if bad.size:
        k = int(bad[0])
        raise InputError(f"field CSV {path!r}: x is not strictly increasing ({x[k]:g} then {x[k + 1]:g} at data rows "
                         f"{k + 1}-{k + 2}); allowed: sorted, distinct x")
    from scipy.interpolate import PchipInterpolator

    return Profile(path, x, mu, PchipInterpolator(x, mu, extrapolate=False))


def _isnum(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False
