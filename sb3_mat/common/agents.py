"""How a VecEnv's sub-envs are agents: the one rule every part of MAT shares.

A multi-agent VecEnv for MAT (``sb3_mat.envs.vec_env_from_parallel`` builds it from any PettingZoo env) has
``K * M`` sub-envs: **sub-env ``i`` is agent ``i % M`` of env copy ``i // M``**. The adapter attaches an
:class:`AgentLayout` to the VecEnv (``venv.agent_layout``), and the replay buffer, the policy, MAT and the
baselines regroup per-sub-env rows through it instead of re-deriving the rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

Rows = TypeVar("Rows")  # a numpy array or a torch tensor whose first axis runs over the sub-envs


@dataclass(frozen=True)
class AgentLayout:
    """``num_copies`` env copies of ``num_agents`` agents each, copy-major."""

    num_agents: int
    num_copies: int

    def __post_init__(self) -> None:
        for name in ("num_agents", "num_copies"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"AgentLayout.{name}={value!r} is invalid: allowed an integer >= 1")

    @classmethod
    def of(cls, n_envs: int, num_agents: int, what: str = "the VecEnv has") -> AgentLayout:
        """The layout of ``n_envs`` sub-envs (or rows) of ``num_agents`` agents; a clear error where they do not divide."""
        if isinstance(num_agents, bool) or not isinstance(num_agents, int) or num_agents < 1:
            raise ValueError(f"num_agents={num_agents!r} is invalid: allowed an integer >= 1")
        if n_envs < num_agents or n_envs % num_agents != 0:
            raise ValueError(
                f"{what} {n_envs} sub-envs, not a multiple of num_agents={num_agents} (sub-env i is agent i % M of "
                "env copy i // M)"
            )
        return cls(num_agents, n_envs // num_agents)

    @property
    def n_envs(self) -> int:
        """The sub-envs, K * M."""
        return self.num_agents * self.num_copies

    def agent(self, i: int) -> int:
        """The agent sub-env ``i`` is."""
        return i % self.num_agents

    def copy(self, i: int) -> int:
        """The env copy sub-env ``i`` belongs to."""
        return i // self.num_agents

    def first_agents(self) -> range:
        """The sub-env of each copy's agent 0 (all agents of a copy start and end their episodes together)."""
        return range(0, self.n_envs, self.num_agents)

    def by_copy(self, rows: Any) -> Any:
        """Per-sub-env rows (K * M, ...) -> (K, M, ...)."""
        return rows.reshape(self.num_copies, self.num_agents, *rows.shape[1:])

    def agent_major(self, rows: Any) -> Any:
        """Per-sub-env rows (K * M, ...) -> (M, K, ...)."""
        return self.by_copy(rows).swapaxes(0, 1)

    def flat(self, grouped: Any) -> Any:
        """(K, M, ...) -> per-sub-env rows (K * M, ...), the inverse of :meth:`by_copy`."""
        return grouped.reshape(self.n_envs, *grouped.shape[2:])


__all__ = ["AgentLayout"]
