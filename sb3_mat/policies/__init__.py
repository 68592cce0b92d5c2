"""Policies of MAT: batched decentralized actors and centralized critics."""

from sb3_mat.policies.mat_policy import MATPolicy, MlpPolicy
from sb3_mat.policies.networks import BatchedMLP, MultiAgentActor, MultiAgentCritic, SetEncoder

__all__ = ["BatchedMLP", "MATPolicy", "MlpPolicy", "MultiAgentActor", "MultiAgentCritic", "SetEncoder"]
