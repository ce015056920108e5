"""The exact wait-or-detour answers of the blocked world: checks of the pieces, and the answers the
README states."""

import numpy as np
import pytest

from oi.envs.fourrooms.layout import four_rooms_layout
from oi.experiments.paper.problems import make_problem
from oi.experiments.studies import blocked_analysis as ba


@pytest.fixture(scope="module")
def world():
    return make_problem("oi/FourRoomsBlocked-v0", 1000).world


def test_belief_is_the_residual_life_of_a_uniform_duration():
    belief = ba.block_belief(4)
    # P(left = l) ∝ P(duration >= l) = (4, 3, 2, 1) / 4, normalised by 10/4.
    np.testing.assert_allclose(belief, [0.4, 0.3, 0.2, 0.1])


def test_transitions_follow_the_paper_slip(world):
    layout = four_rooms_layout()
    P = ba.cell_transitions(world)
    np.testing.assert_allclose(P.sum(axis=-1), 1.0)
    # (3, 5) moving right into (3, 6): 2/3 through when open; blocked (code 1), the move fails
    # and a slip goes to one of the three other neighbours.
    c, h = layout.index[3, 5], layout.index[3, 6]
    assert P[0, 3, c, h] == pytest.approx(2 / 3 + 1 / 3 / 4)
    assert P[1, 3, c, h] == 0.0
    assert P[1, 3, c, c] == pytest.approx(2 / 3)


def test_evaluation_solves_the_bellman_equation_and_nothing_beats_the_optimum(world):
    layout = four_rooms_layout()
    P = ba.cell_transitions(world)
    Q = ba.optimal_action_values(world, P)
    policy = np.einsum("l,blac->bac", ba.block_belief(world.max_block), Q).argmin(axis=1)
    V = ba.evaluate(world, P, policy)
    # V(b, l, c) = 1 + sum_c' P(c' | c, policy) V(after the tick), the goal worth 0.
    M = P[np.arange(P.shape[0])[:, None], policy, np.arange(world.n_cells)[None, :]]
    after = ba._next_values(V, world)
    rhs = 1.0 + np.einsum("bcd,bld->blc", M, after)
    rhs[:, :, world.goal] = 0.0
    np.testing.assert_allclose(V, rhs, atol=1e-6)
    optimum = Q.min(axis=2)
    optimum[:, :, world.goal] = 0.0
    assert np.all(optimum - 1e-6 <= V)
    # Next to the goal: one step down reaches it with 2/3 + 1/3 x 1/4 (four empty neighbours).
    above = layout.index[6, 9]
    assert P[1, 1, above, world.goal] == pytest.approx(0.75)


def test_waiting_beats_the_detour_under_the_papers_slip_but_not_move_then_slip():
    layout = four_rooms_layout()
    paper = ba.wait_or_detour(make_problem("oi/FourRoomsBlocked-v0", slip="paper").world, layout)
    other = ba.wait_or_detour(make_problem("oi/FourRoomsBlocked-v0",
                                           slip="move_then_slip").world, layout)
    north_west = paper[0]
    assert (north_west.blocked, north_west.other) == ((3, 6), (6, 2))
    assert north_west.toward_blocked == pytest.approx(27.81, abs=0.01)
    assert north_west.detour == pytest.approx(29.21, abs=0.01)
    assert other[0].toward_blocked == pytest.approx(22.18, abs=0.01)
    assert other[0].detour == pytest.approx(19.99, abs=0.01)
    # Heading into a blocked hallway that is not on the way is never better.
    assert all(c.detour < c.toward_blocked for c in paper if c.blocked == (6, 2))
