"""The any-law threshold route at many sizes at once (numerics.lawroots, a locus's
nodes) against the same route one size at a time, and the pieces it is built of."""

from __future__ import annotations

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold.configurations.base import STACK_COST, continued, structures
from flowthreshold.numerics import chebfit, sem
from flowthreshold.numerics.pencil import newton_update

SIZES = np.geomspace(0.8, 3000.0, 17)


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
def test_stacked_roots_agree_with_one_size_at_a_time(config, bc):
    """Glass beads, 17 sizes 0.8..3000 d, starts 1e-8 and 1e-3 off (a locus's
    interpolant, a coarser one): every size solved, within a third of the two
    estimates of the one-size route's root (from its own guess), its estimate <= 1e-11
    (the nodes' tolerance at a locus's default)."""
    cfg = ft.configurations.get(config)
    mat = ft.GLASS_BEADS
    walls = cfg.walls(bc)
    ref = {}
    for s in SIZES:
        try:
            ref[float(s)] = cfg.spectral_law(float(s), mat, walls, 0.0)
        except ft.FlowThresholdError:
            pass  # none below mu_2 at a small Dirichlet size: not a case of this test
    sizes = np.array(sorted(ref))
    assert sizes.size >= 12
    e = np.array([ref[s].excess for s in sizes])
    for rel in (1e-8, -1e-3):
        starts = e * (1.0 + rel * np.cos(3.0 * np.arange(sizes.size)))
        got = cfg.spectral_law_started(sizes, starts, mat, walls)
        for s, g in zip(sizes, got, strict=True):
            one = ref[float(s)]
            assert g is not None and g.method == "spectral"
            assert abs(g.excess - one.excess) <= (g.error + one.error) / 3
            assert 0.0 < g.error <= 1e-11 * g.excess


def test_stacked_roots_leave_what_they_cannot_do_to_one_size_at_a_time(monkeypatch):
    """A start 30 % off (beyond what the domain is cut for) and one beyond mu_2 are
    still solved, by the one-size route; the stack solves the rest."""
    cfg = ft.configurations.get("annular")
    mat = ft.GLASS_BEADS
    walls = cfg.walls()
    sizes = np.geomspace(2.0, 200.0, 8)
    e = np.array([cfg.spectral_law(float(s), mat, walls, 0.0).excess for s in sizes])
    starts = e * (1.0 + 1e-8)
    starts[2] = 0.7 * e[2]
    starts[5] = 2.0 * (mat.law.mu_2 - mat.mu_s)
    alone = []
    real = type(cfg).spectral_law

    def counted(self, size, material, walls, rtol, start=None):
        alone.append(size)
        return real(self, size, material, walls, rtol, start=start)

    monkeypatch.setattr(type(cfg), "spectral_law", counted)
    got = cfg.spectral_law_started(sizes, starts, mat, walls)
    assert sorted(alone) == sorted([float(sizes[2]), float(sizes[5])])
    for g, x in zip(got, e, strict=True):
        assert g is not None and abs(g.excess - x) <= 1e-12 * x


def test_structures_group_neighbouring_element_counts():
    """Counts 5 (two meshes), 6 (28), 7 (5), 12 (one): the two of 5 join the stack of
    6 (a stack of their own costs STACK_COST + 2 x 5, padding them 2 x 1), 7 stays
    apart (padding the 30 to 7 costs 30 > STACK_COST), the lone 12 is left to be
    solved alone (STACK_COST, against STACK_COST + 12); a padded mesh keeps its
    edges and halves its longest element."""
    def mesh(n):
        return np.concatenate([[0.0], np.geomspace(0.01, 1.0, n)])

    edges = [mesh(5)] * 2 + [mesh(6)] * 28 + [mesh(7)] * 5 + [mesh(12)]
    got = {int(st.shape[1]) - 1: rows.tolist() for rows, st in structures(edges)}
    assert got == {6: [0, 1, *range(2, 30)], 7: list(range(30, 35))}
    assert 2 * 1 < STACK_COST + 2 * 5 and 30 > STACK_COST
    padded = dict((int(st.shape[1]) - 1, st) for _, st in structures(edges))[6][0]
    assert set(mesh(5).tolist()) <= set(padded.tolist()) and padded.size == 7
    assert padded[-1] - padded[-2] == pytest.approx(0.5 * (1.0 - np.geomspace(0.01, 1.0, 5)[-2]), rel=1e-15)


def test_mesh_helpers_cut_and_grade_exactly():
    """subdivided: elements longer than the limit cut into equal parts, the rest kept;
    graded_into: elements shrinking by 4 towards the first edge until it is at most the
    width, every old edge kept."""
    out = sem.subdivided(np.array([0.0, 1.0, 1.5, 4.0]), 1.0)
    assert out.tolist() == pytest.approx([0.0, 1.0, 1.5, 1.5 + 2.5 / 3, 1.5 + 5.0 / 3, 4.0], rel=1e-15)
    g = sem.graded_into(np.array([0.0, 1.0, 2.0]), 0.05)
    assert g.tolist() == pytest.approx([0.0, 1 / 64, 1 / 16, 1 / 4, 1.0, 2.0], rel=1e-15)
    assert sem.graded_into(np.array([0.0, 1.0]), 2.0).tolist() == [0.0, 1.0]


def test_a_stack_with_a_new_potential_is_the_stack_made_with_it():
    """FormStack.with_potential gives the banded matrices and quotients of a stack
    built with that potential; a constant p gives those of p as an array."""
    rng = np.random.default_rng(3)
    edges = np.cumsum(rng.uniform(0.2, 1.0, (4, 6)), axis=1)
    edges[:, 0] = 0.0
    x = sem.element_nodes(edges, 9)
    q1, q2 = np.sin(x), np.cos(3 * x)
    a = sem.FormStack(edges, 9, 2.0, q1, 1.0 + x, sem.NATURAL, sem.DIRICHLET).with_potential(q2)
    b = sem.FormStack(edges, 9, np.full(x.shape, 2.0), q2, 1.0 + x, sem.NATURAL, sem.DIRICHLET)
    X = rng.normal(size=(4, a.unknowns))
    for j in range(4):
        assert np.allclose(a.banded_at(j, 0.3), b.banded_at(j, 0.3), rtol=1e-13, atol=1e-13)
    qa, sa = a.quotients(np.arange(4), X)
    qb, sb = b.quotients(np.arange(4), X)
    assert np.allclose(qa, qb, rtol=1e-13) and np.allclose(sa, sb, rtol=1e-13)


def test_newton_steps_in_the_source_stay_below_the_pole():
    """A Newton step in the Jop law's source at the wall, S = dmu e/(dmu - e): the
    update e + step to first order, below mu_2 - mu_s however long the step (in e it
    would cross the pole); the linear law's is e + step exactly."""
    law = ft.GLASS_BEADS.law
    top = law.mu_2 - law.mu_s
    e = 0.9 * top
    for step in (1e-9, 1e-6):
        assert newton_update(law, e, step) == pytest.approx(e + step, rel=10 * step / (top - e) * step / e + 1e-15)
    assert 0.9 * top < newton_update(law, e, 0.5 * top) < top
    assert newton_update(ft.DISKS.law, 0.1, 0.05) == pytest.approx(0.15, rel=1e-15)


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
def test_continued_starts_solve_a_locus_first_nodes(config):
    """The first nodes of a glass-bead locus (base.continued, from the largest size
    down, in the law's source): each the one-size route's root from scratch, within
    the two estimates."""
    cfg = ft.configurations.get(config)
    mat = ft.GLASS_BEADS
    walls = cfg.walls()
    sizes = np.exp(chebfit.nodes(7, 0.0, np.log(200.0)))
    got = continued(cfg, cfg.spectral_law)(sizes, mat, walls)
    for s, g in zip(sizes, got, strict=True):
        ref = cfg.spectral_law(float(s), mat, walls, 0.0)
        assert g is not None and abs(g.excess - ref.excess) <= g.error + ref.error


@pytest.mark.parametrize("config, nodes", [("annular", 65), ("chute", 129)])
def test_a_wide_jop_locus_is_interpolated(config, nodes):
    """Glass beads over sizes 1..1e5 (200 points): the nested counts from 9 (9, 17, 33,
    65, 129: the chain from 7 would stop at 49, 97 being more than a 200-point locus
    pays for), up to as many nodes as points (less the checks); between the nodes
    within a third of the estimates (plus the reference's) of the one-size route."""
    cfg = ft.configurations.get(config)
    L = ft.locus(config, np.geomspace(1.0, 1e5, 200), ft.GLASS_BEADS)
    assert L.route == f"chebyshev interpolation in log(size), {nodes} nodes"
    for k in (3, 50, 101, 150, 197):
        ref = cfg.spectral_law(float(L.sizes[k]), ft.GLASS_BEADS, cfg.walls(), 0.0)
        assert abs(L.excess[k] - ref.excess) <= L.error_estimates[k] / 3 + ref.error
        assert L.error_estimates[k] <= 1e-10 * L.excess[k]


@pytest.mark.parametrize("config", ["annular", "chute"])
def test_a_short_jop_locus_is_interpolated_when_its_stacked_nodes_cost_less(config):
    """40 glass-bead sizes over 1..200: 49 nodes (7 alone, 42 and the checks stacked, at
    loci.STACKED_COST a point) cost less than the 40 points solved one by one, so the
    locus is interpolated; at sizes between the nodes within a third of its estimates
    (plus the reference's) of the one-size route."""
    from flowthreshold.loci import STACKED_COST

    assert 7 + STACKED_COST * (49 - 7 + 4) <= 40 < 49
    cfg = ft.configurations.get(config)
    L = ft.locus(config, np.geomspace(1.0, 200.0, 40), ft.GLASS_BEADS)
    assert L.route == "chebyshev interpolation in log(size), 49 nodes"
    for k in (1, 17, 38):
        ref = cfg.spectral_law(float(L.sizes[k]), ft.GLASS_BEADS, cfg.walls(), 0.0)
        assert abs(L.excess[k] - ref.excess) <= L.error_estimates[k] / 3 + ref.error
