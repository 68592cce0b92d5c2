"""Prioritized replay of joint transitions (Schaul et al. 2016; the paper's Section III-B): vectorized sum trees, one
per agent (the paper's buffer ``B_m``) or one shared by all agents (``joint=True``), on top of
:class:`~sb3_mat.common.buffers.MultiAgentReplayBuffer`."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from sb3_mat.common.buffers import MultiAgentReplayBuffer, MultiAgentReplayBufferSamples
from sb3_mat.common.files import short_repr


class SumTrees:
    """``G`` sum trees over ``capacity`` leaves each, as one array; every operation is vectorized.

    ``tree[g, 1]`` is tree ``g``'s total; the children of node ``i`` are ``2 i`` and ``2 i + 1``;
    leaf ``j`` is node ``size + j`` with ``size`` the capacity rounded up to a power of two.
    """

    def __init__(self, num_trees: int, capacity: int) -> None:
        self.size = 1 << max(0, int(capacity - 1).bit_length())
        self.depth = self.size.bit_length() - 1
        self.tree = np.zeros((num_trees, 2 * self.size))

    def total(self) -> np.ndarray:
        """The sum of each tree's leaves, shape (G,)."""
        return self.tree[:, 1]

    def leaves(self, leaf: np.ndarray) -> np.ndarray:
        """Leaf values: ``leaf`` (G, B) -> (G, B)."""
        return np.take_along_axis(self.tree, leaf + self.size, axis=1)

    def update(self, leaf: np.ndarray, value: np.ndarray) -> None:
        """Set leaves ``leaf`` (G, B) to ``value`` (G, B) and recompute their ancestors."""
        rows = np.arange(self.tree.shape[0])[:, None]
        node = leaf + self.size
        self.tree[rows, node] = value
        for _ in range(self.depth):
            node = node >> 1
            self.tree[rows, node] = self.tree[rows, 2 * node] + self.tree[rows, 2 * node + 1]

    def find(self, mass: np.ndarray) -> np.ndarray:
        """The leaf holding each prefix-sum ``mass`` (G, B), with 0 <= mass < total."""
        rows = np.arange(self.tree.shape[0])[:, None]
        node = np.ones(mass.shape, dtype=np.int64)
        mass = mass.copy()
        for _ in range(self.depth):
            left = self.tree[rows, 2 * node]
            right = mass >= left
            mass -= left * right
            node = 2 * node + right
        return node - self.size


class PrioritizedMultiAgentReplayBuffer(MultiAgentReplayBuffer):
    """Prioritized replay (Schaul et al., 2016) with one sum tree per agent (the paper's ``B_m``), or one for all.

    Priority ``p = (|delta_m| + epsilon)^alpha``; a new transition gets the agent's current
    maximum priority; agent ``m`` samples with ``P = p / sum p`` (stratified, one draw per
    equal segment of the total); importance weights ``w = (K P)^-beta`` are divided by their
    maximum over the batch (so the constant ``K`` cancels), and ``beta`` may be annealed
    linearly to 1 over ``beta_anneal_steps`` samples (off by default, as in the paper).

    With ``joint=True`` one tree holds joint priorities ``p = (max_m |delta_m| + epsilon)^alpha`` (a transition any
    agent's critic finds surprising is replayed for all), and one batch with its weights serves every agent: the
    agents' batches are one sample (:attr:`shared_sample`), so MAT computes the target actions once for all of them.

    :param alpha: the priority exponent (the paper's beta = 0.6).
    :param beta: the importance exponent (the paper's mu = 0.4).
    :param epsilon: added to |delta| so that no priority is 0 (the paper's 0.001).
    :param beta_anneal_steps: anneal beta to 1 over this many ``sample`` calls; 0 keeps it fixed.
    :param joint: one sum tree of joint priorities for all agents (True), or one per agent (False: the paper's).
    See :class:`MultiAgentReplayBuffer` for the other parameters.
    """

    def __init__(
        self,
        *args: Any,
        alpha: float = 0.6,
        beta: float = 0.4,
        epsilon: float = 1e-3,
        beta_anneal_steps: int = 0,
        joint: bool = False,
        **kwargs: Any,
    ) -> None:
        for name, value, lo in (("alpha", alpha, 0.0), ("beta", beta, 0.0), ("epsilon", epsilon, 0.0)):
            if not np.isfinite(value) or value < lo:
                raise ValueError(f"{name}={value!r} is invalid: allowed a finite number >= {lo}")
        if epsilon == 0:
            raise ValueError("epsilon=0 is invalid: allowed a finite number > 0")
        if beta_anneal_steps < 0:
            raise ValueError(f"beta_anneal_steps={beta_anneal_steps!r} is invalid: allowed an integer >= 0")
        if not isinstance(joint, (bool, np.bool_)):
            raise ValueError(f"joint={joint!r} is invalid: allowed True or False")
        super().__init__(*args, **kwargs)
        self.joint = bool(joint)
        self.alpha = alpha
        self.beta0 = beta
        self.epsilon = epsilon
        self.beta_anneal_steps = beta_anneal_steps
        self.num_samples = 0
        trees = 1 if self.joint else self.num_agents
        self.trees = SumTrees(trees, self.buffer_size * self.num_copies)
        self.max_priority = np.ones(trees)

    @property
    def shared_sample(self) -> bool:
        return self.joint

    @property
    def beta(self) -> float:
        """The current importance exponent."""
        if self.beta_anneal_steps == 0:
            return self.beta0
        frac = min(1.0, self.num_samples / self.beta_anneal_steps)
        return self.beta0 + frac * (1.0 - self.beta0)

    def _on_add(self, row: int) -> None:
        slots = row * self.num_copies + np.arange(self.num_copies)
        leaf = np.broadcast_to(slots, (len(self.max_priority), self.num_copies))
        self.trees.update(leaf, np.broadcast_to(self.max_priority[:, None], leaf.shape))

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> MultiAgentReplayBufferSamples:  # type: ignore[override]
        """One batch per agent, each drawn from that agent's priorities (``joint``: one batch for all of them)."""
        total = self.trees.total()[:, None]
        segment = total / batch_size
        mass = (np.arange(batch_size) + np.random.random((len(total), batch_size))) * segment
        mass = np.minimum(mass, np.nextafter(total, 0))
        slots = np.minimum(self.trees.find(mass), self.num_slots - 1)
        probs = self.trees.leaves(slots) / total  # P_{m,k}
        weights = (self.num_slots * probs) ** -self.beta
        weights /= weights.max(axis=1, keepdims=True)
        self.num_samples += 1
        shape = (self.num_agents, batch_size)  # a joint batch serves every agent
        return self._get_samples(
            np.broadcast_to(slots, shape), env=env, weights=np.broadcast_to(weights, shape).astype(np.float32)
        )

    def state_dict(self) -> dict[str, np.ndarray]:
        state = super().state_dict()
        state["trees"] = self.trees.tree
        state["max_priority"] = self.max_priority
        state["num_samples"] = np.array(self.num_samples, dtype=np.int64)
        return state

    def load_state_dict(self, state: Any) -> None:
        self.check_layout(state)
        if "trees" not in state:
            raise ValueError("the replay buffer holds no priorities (a uniform buffer): this model's buffer is prioritized")
        trees, top = np.asarray(state["trees"]), np.asarray(state["max_priority"])
        if trees.shape != self.trees.tree.shape:
            kinds = {True: "joint priorities", False: "priorities per agent"}
            saved = kinds[trees.ndim == 2 and len(trees) == 1 < self.num_agents] if trees.ndim == 2 else f"shape {trees.shape}"
            raise ValueError(
                f"the replay buffer holds {saved}: this model's buffer has {kinds[self.joint]} (replay_buffer_kwargs "
                f"joint={self.joint})"
            )
        if not (trees.dtype.kind == "f" and np.isfinite(trees).all() and (trees >= 0).all()):
            raise ValueError("the replay buffer's priorities hold NaN, inf or negative values: allowed finite priorities >= 0")
        if top.shape != self.max_priority.shape or not (np.isfinite(top).all() and (top > 0).all()):
            allowed = f"allowed {len(self.max_priority)} finite numbers > 0"
            raise ValueError(f"the replay buffer's max_priority {short_repr(top)} is invalid: {allowed}")
        count = np.asarray(state["num_samples"])
        if count.shape != () or count.dtype.kind not in "iu" or int(count) < 0:
            raise ValueError(f"the replay buffer's num_samples {short_repr(count)} is invalid: allowed an integer >= 0")
        super().load_state_dict(state)
        self.trees.tree[...] = state["trees"]
        self.max_priority = np.array(state["max_priority"], dtype=np.float64)
        self.num_samples = int(state["num_samples"])

    def update_priorities(self, slots: np.ndarray, td_errors: np.ndarray) -> None:
        """Set the priorities of ``slots`` (M, B) from their TD errors ``delta`` (M, B); ``joint``: of each transition
        from the largest of its agents' errors."""
        errors = np.abs(td_errors)
        if self.joint:
            slots, errors = slots[:1], errors.max(axis=0, keepdims=True)
        priorities = (errors + self.epsilon) ** self.alpha
        self.trees.update(slots, priorities)
        self.max_priority = np.maximum(self.max_priority, priorities.max(axis=1))


__all__ = ["PrioritizedMultiAgentReplayBuffer", "SumTrees"]
