"""Policies of MAT."""

from sb3_mat.policies.mat_policy import BatchedMLP, MATPolicy, MlpPolicy, MultiAgentActor, MultiAgentCritic

__all__ = ["BatchedMLP", "MATPolicy", "MlpPolicy", "MultiAgentActor", "MultiAgentCritic"]
