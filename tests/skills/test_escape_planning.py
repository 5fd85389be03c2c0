"""Escape planning on constructed cases with known answers, two and three agents, against Alg. 3."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ompl")

from skills.topology.entanglement import Manipulator, secure_entanglement, secure_pair  # noqa: E402
from skills.topology.escape_planning import (  # noqa: E402
    ArmChain,
    HeldObject,
    _interpolate,
    _Scene,
    capsule_distances,
    escape_planning,
    linking_numbers,
)
from tests.skills.test_entanglement import (  # noqa: E402
    BASKET,
    HOOK_IN_LEFT,
    HOOK_OUT_LEFT,
    RING,
    nao_forearm_chain,
)

BUDGET = 600  # RRT iterations for a "secure" verdict (a few seconds on a loaded 2-core machine)

# The basket: its handle loop (wire radius 5 mm) and its tub below the rim as 24 balls of 4.5 cm.
_x, _y, _z = np.meshgrid(
    np.linspace(-0.13, 0.13, 4), np.linspace(-0.08, 0.08, 3), [0.06, 0.15], indexing="ij"
)
BASKET_OBJECT = HeldObject(BASKET, 0.005, np.column_stack([_x.ravel(), _y.ravel(), _z.ravel()]), 0.045)
RING_OBJECT = HeldObject(RING, 0.02)  # the unit ring, wire radius 2 cm
ARM_RADIUS_BASKET, ARM_RADIUS_RING = 0.01, 0.03


def basket_forearm(side: float, direction: float, length: float = 0.2) -> np.ndarray:
    """The NAO arm of the Alg. 3 tests, its forearm ``length`` from the elbow (0.114 in those tests)."""
    chain = nao_forearm_chain(side, direction)
    chain[2] = chain[1] + [0.0, direction * length, 0.0]
    return chain


def ring_hook(degrees: float, *, inward: bool = False) -> np.ndarray:
    """The C hook of the Alg. 3 tests around the unit ring's wire at azimuth ``degrees``.

    Outward: the hook's arc is inside the ring, its opening (tip-base) outside; inward: the reverse.
    """
    angle = np.radians(degrees) - np.pi
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (HOOK_IN_LEFT if inward else HOOK_OUT_LEFT) @ rotation.T


def plan(chains: list[np.ndarray], held: HeldObject, radius: float, **options):
    return escape_planning([ArmChain(chain, radius) for chain in chains], held, iterations=BUDGET, **options)


def assert_escape_is_collision_free(result, chains, held, radius):
    """Re-check the reported path independently, eight times finer than the planner's step."""
    assert not result.secure and result.path is not None
    assert np.allclose(result.path[0], [0, 0, 0, 0, 0, 0, 1])
    assert np.linalg.norm(result.path[-1, :3]) >= result.distance
    scene = _Scene([ArmChain(chain, radius) for chain in chains], held)
    fine = np.concatenate(
        [
            _interpolate(a, b, scene.contact.min() / 8, 2 * scene.object_radius)
            for a, b in zip(result.path[:-1], result.path[1:], strict=True)
        ]
    )
    assert scene.margins(fine).min() > 0.0


TWO_AGENT_CASES = {
    # name: (chains, object, arm radius, known answer)
    "basket forearms opposite": (
        [basket_forearm(-1, -1), basket_forearm(+1, +1)],
        BASKET_OBJECT,
        ARM_RADIUS_BASKET,
        True,
    ),
    "basket forearms same direction": (
        [basket_forearm(-1, -1), basket_forearm(+1, -1)],
        BASKET_OBJECT,
        ARM_RADIUS_BASKET,
        False,
    ),
    "ring hooks outward, opposite": ([ring_hook(180), ring_hook(0)], RING_OBJECT, ARM_RADIUS_RING, True),
    "ring hooks inward, opposite": (
        [ring_hook(180, inward=True), ring_hook(0, inward=True)],
        RING_OBJECT,
        ARM_RADIUS_RING,
        False,
    ),
}


@pytest.mark.parametrize("name", sorted(TWO_AGENT_CASES))
def test_two_agents_escape_planning_agrees_with_alg3_and_the_known_answer(name):
    chains, held, radius, known = TWO_AGENT_CASES[name]
    result = plan(chains, held, radius)
    alg3 = secure_pair(Manipulator(chains[0]), Manipulator(chains[1]), held.loop)
    assert result.secure == known, result.reason
    assert alg3.secure == known, alg3.reason
    if known:
        assert result.iterations_used == BUDGET and result.path is None
        assert 0.0 < result.largest_distance < result.distance
    else:
        assert_escape_is_collision_free(result, chains, held, radius)


def test_ring_three_outward_hooks_at_120_degrees_are_secure_though_every_pair_lets_it_escape():
    hooks = [ring_hook(0), ring_hook(120), ring_hook(240)]
    together = plan(hooks, RING_OBJECT, ARM_RADIUS_RING)
    assert together.secure, together.reason
    assert together.linking_numbers == (-1, -1, -1)
    assert together.largest_distance < 0.5 * together.distance
    pair = hooks[:2]  # the same with one hook removed (any one: the three are alike): an escape is found
    alone = plan(pair, RING_OBJECT, ARM_RADIUS_RING)
    assert_escape_is_collision_free(alone, pair, RING_OBJECT, ARM_RADIUS_RING)
    # Alg. 3 ("any secure pair") calls these non-coplanar pairs secure: the escape shows it wrong here.
    assert secure_pair(Manipulator(hooks[0]), Manipulator(hooks[1]), RING).secure


def test_ring_three_hooks_within_60_degrees_are_not_secure():
    hooks = [ring_hook(0), ring_hook(30), ring_hook(60)]
    result = plan(hooks, RING_OBJECT, ARM_RADIUS_RING)
    assert_escape_is_collision_free(result, hooks, RING_OBJECT, ARM_RADIUS_RING)
    assert secure_entanglement([Manipulator(hook) for hook in hooks], RING).secure  # Alg. 3 differs


def test_the_nao_forearms_of_the_alg3_tests_slip_off_by_a_twist():
    """The Alg. 3 basket fixture (forearms 0.114 m): Alg. 3 says secure; a yaw of the handle frees it."""
    chains = [nao_forearm_chain(-1, -1), nao_forearm_chain(+1, +1)]
    assert secure_pair(Manipulator(chains[0]), Manipulator(chains[1]), BASKET).secure
    result = escape_planning(
        [ArmChain(chain, ARM_RADIUS_BASKET) for chain in chains], BASKET_OBJECT, iterations=3000
    )
    assert_escape_is_collision_free(result, chains, BASKET_OBJECT, ARM_RADIUS_BASKET)


def test_unlinked_chains_are_not_secure_without_planning():
    withdrawn = [ring_hook(0) + [0.5, 0.0, 0.0], ring_hook(180) - [0.5, 0.0, 0.0]]
    assert linking_numbers([ArmChain(hook) for hook in withdrawn], RING) == (0, 0)
    result = plan(withdrawn, RING_OBJECT, ARM_RADIUS_RING)
    assert not result.secure and result.iterations == 0 and "linking" in result.reason


def test_same_seed_same_path_and_bad_input():
    chains = [ring_hook(180, inward=True), ring_hook(0, inward=True)]
    first = plan(chains, RING_OBJECT, ARM_RADIUS_RING, seed=3)
    second = plan(chains, RING_OBJECT, ARM_RADIUS_RING, seed=3)
    assert np.array_equal(first.path, second.path)
    with pytest.raises(ValueError, match="intersects"):
        plan(chains, RING_OBJECT, 0.2)
    with pytest.raises(ValueError, match="iterations"):
        escape_planning([ArmChain(chains[0], 0.01)], RING_OBJECT, iterations=0)
    with pytest.raises(ValueError, match="at least one"):
        escape_planning([], RING_OBJECT)


def test_capsule_distances_against_brute_force():
    rng = np.random.default_rng(0)
    a0, a1, b0, b1 = (rng.normal(size=(5, 3)) for _ in range(4))
    b1[0] = b0[0]  # a point
    exact = capsule_distances(a0, a1, b0, b1)
    s = np.linspace(0.0, 1.0, 401)
    for i in range(5):
        for j in range(5):
            pa = a0[i] + s[:, None] * (a1[i] - a0[i])
            pb = b0[j] + s[:, None] * (b1[j] - b0[j])
            brute = np.linalg.norm(pa[:, None] - pb[None], axis=2).min()
            assert exact[i, j] == pytest.approx(brute, abs=5e-3)
            assert exact[i, j] <= brute + 1e-12
