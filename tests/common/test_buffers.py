"""Replay buffers: the joint regrouping and the vectorized sum trees of prioritized replay."""

import numpy as np
import pytest
from gymnasium import spaces
from scipy import stats

from sb3_mat.common.buffers import MultiAgentReplayBuffer
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer, SumTrees

OBS = spaces.Box(0, 1, (3,), np.float32)
ACT = spaces.Box(-1, 1, (2,), np.float32)


def make(cls=PrioritizedMultiAgentReplayBuffer, size=64, copies=2, agents=2, **kw):
    return cls(size, OBS, ACT, device="cpu", n_envs=copies * agents, num_agents=agents, **kw)


def add_steps(buffer, steps, copies=2, agents=2, done_at=None):
    for t in range(steps):
        n = copies * agents
        obs = np.full((n, 3), t, np.float32) + np.arange(n)[:, None] / 100
        done = np.full(n, t == done_at)
        infos = [{"TimeLimit.truncated": False} for _ in range(n)]
        buffer.add(obs, obs + 1, np.zeros((n, 2)), np.arange(n, dtype=np.float32) + 10 * t, done, infos)


def test_sum_tree_totals_and_find():
    tree = SumTrees(2, 5)
    tree.update(np.array([[0, 1, 2, 3, 4], [0, 1, 2, 3, 4]]), np.array([[1.0, 2, 3, 4, 5], [5.0, 0, 0, 0, 5]]))
    assert tree.total().tolist() == [15.0, 10.0]
    # prefix sums of tree 0: [0,1) -> 0, [1,3) -> 1, [3,6) -> 2, [6,10) -> 3, [10,15) -> 4
    assert tree.find(np.array([[0.0, 0.99, 1.0, 5.9, 6.0, 14.9], [0.0, 4.9, 5.0, 9.9, 7.0, 1.0]])).tolist() == [
        [0, 0, 1, 2, 3, 4],
        [0, 0, 4, 4, 4, 0],
    ]
    tree.update(np.array([[2], [2]]), np.array([[10.0], [1.0]]))
    assert tree.total().tolist() == [22.0, 11.0]
    assert tree.leaves(np.array([[2, 4], [2, 4]])).tolist() == [[10.0, 5.0], [1.0, 5.0]]


def test_regrouping_into_joint_transitions():
    buffer = make(MultiAgentReplayBuffer)
    add_steps(buffer, 3)
    assert buffer.num_slots == 6  # 3 rows x 2 copies
    data = buffer._get_samples(np.array([[3], [3]]))  # slot 3 = row 1, copy 1 = sub-envs 2 and 3
    state = data.observations[0, 0].numpy()
    np.testing.assert_allclose(state, np.concatenate([np.full(3, 1.02), np.full(3, 1.03)]), rtol=1e-6)
    assert data.rewards[:, 0, 0].tolist() == [12.0, 13.0]  # each agent its own reward
    assert data.weights is None


def test_chi_square_sampling_frequencies():
    np.random.seed(0)
    buffer = make(size=8, copies=1, agents=2)
    add_steps(buffer, 8, copies=1)
    slots = np.tile(np.arange(8), (2, 1))
    td = np.array([np.arange(1, 9), np.arange(8, 0, -1)], dtype=float)
    buffer.update_priorities(slots, td)
    priorities = (td + 1e-3) ** 0.6
    expected_p = priorities / priorities.sum(axis=1, keepdims=True)
    counts = np.zeros((2, 8))
    rounds = 400
    for _ in range(rounds):
        data = buffer.sample(32)
        for m in range(2):
            counts[m] += np.bincount(data.indices[m], minlength=8)
    for m in range(2):
        _, p_value = stats.chisquare(counts[m], expected_p[m] * counts[m].sum())
        assert p_value > 0.01, (m, counts[m], expected_p[m])
    # agent 0 favours the late slots, agent 1 the early ones
    assert counts[0, 7] > counts[0, 0] and counts[1, 0] > counts[1, 7]


def test_max_priority_insertion_and_weights():
    buffer = make(size=16, copies=1)
    add_steps(buffer, 4, copies=1)
    buffer.update_priorities(np.array([[0, 1], [0, 1]]), np.array([[3.0, 0.0], [0.5, 0.1]]))
    p_max = (3.0 + 1e-3) ** 0.6
    assert buffer.max_priority[0] == pytest.approx(p_max)
    assert buffer.max_priority[1] == pytest.approx(1.0)  # initial maximum 1 is still the largest
    add_steps(buffer, 1, copies=1)
    assert buffer.trees.leaves(np.array([[4], [4]]))[:, 0].tolist() == pytest.approx([p_max, 1.0])
    data = buffer.sample(64)
    w = data.weights.numpy()
    assert (w <= 1.0 + 1e-6).all() and (w > 0).all()
    assert np.isclose(w.max(axis=1), 1.0).all()
    # w = (N P)^-0.4 / max: the sample of least probability has weight 1
    probs = buffer.trees.leaves(data.indices) / buffer.trees.total()[:, None]
    expected = (probs / probs.min(axis=1, keepdims=True)) ** -0.4
    np.testing.assert_allclose(w[..., 0], expected, rtol=1e-5)


def test_beta_annealing():
    buffer = make(beta_anneal_steps=10)
    add_steps(buffer, 2)
    assert buffer.beta == pytest.approx(0.4)
    for _ in range(5):
        buffer.sample(4)
    assert buffer.beta == pytest.approx(0.7)
    for _ in range(10):
        buffer.sample(4)
    assert buffer.beta == 1.0


def test_importance_weights_follow_the_annealed_beta():
    """w = (K P)^-beta / max over the batch, with P from priorities (|delta| + eps)^alpha set by hand and beta
    annealed from 0.4 to 1 over 10 samples: beta 0.4 at the first sample, 0.4 + 0.6 * 5 / 10 = 0.7 at the sixth."""
    buffer = make(size=16, copies=1, beta_anneal_steps=10)
    add_steps(buffer, 4, copies=1)
    deltas = np.array([[3.0, 0.0, 0.5, 0.1], [1.0, 2.0, 0.0, 0.3]])
    buffer.update_priorities(np.tile(np.arange(4), (2, 1)), deltas)
    p = (np.abs(deltas) + 1e-3) ** 0.6
    probs = p / p.sum(axis=1, keepdims=True)  # K = 4 slots, slot k = row k (one env copy)
    for beta, skip in ((0.4, 0), (0.7, 4)):
        for _ in range(skip):
            buffer.sample(8)
        data = buffer.sample(64)
        raw = (4 * probs[np.arange(2)[:, None], data.indices]) ** -beta
        np.testing.assert_allclose(data.weights.numpy()[..., 0], raw / raw.max(axis=1, keepdims=True), rtol=1e-5)


def test_timeouts_and_dones():
    buffer = make(MultiAgentReplayBuffer)
    add_steps(buffer, 3, done_at=2)
    data = buffer._get_samples(np.array([[0, 4, 5], [0, 4, 5]]))
    assert data.dones[0, :, 0].tolist() == [0.0, 1.0, 1.0]


@pytest.mark.parametrize(
    ("kw", "match"), [({"alpha": -1}, "alpha"), ({"epsilon": 0.0}, "epsilon"), ({"beta_anneal_steps": -3}, "beta_anneal")]
)
def test_bad_buffer_settings(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)
    with pytest.raises(ValueError, match="multiple of num_agents"):
        PrioritizedMultiAgentReplayBuffer(8, OBS, ACT, n_envs=3, num_agents=2)


def test_a_checkpoint_naming_the_prioritized_buffer_by_its_old_module_unpickles_to_it():
    """Runs saved before the class moved to sb3_mat.common.prioritized pickle it as sb3_mat.common.buffers's."""
    import pickle

    from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer

    pickled = pickle.dumps(PrioritizedMultiAgentReplayBuffer, protocol=0)  # a GLOBAL opcode: module and name as text
    old = pickled.replace(b"sb3_mat.common.prioritized", b"sb3_mat.common.buffers")
    assert b"sb3_mat.common.buffers" in old and pickle.loads(old) is PrioritizedMultiAgentReplayBuffer
