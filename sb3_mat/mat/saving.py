"""Saving and loading MAT: atomic saves, policy-only checkpoints, and replay buffers that load without a pickle."""

from __future__ import annotations

import os
import pathlib
import zipfile
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DDPG

from sb3_mat.common.files import atomic_path, check_zip_sizes


class SavingMixin(DDPG):
    """MAT's overrides of SB3's saving and loading (mixed into :class:`~sb3_mat.mat.MAT`)."""

    num_agents: int
    agent_layout: Any
    replay_buffer: Any

    def save(
        self, path: Any, exclude: Any = None, include: Any = None, optimizers: bool = True, policy_only: bool = False
    ) -> None:
        """SB3's ``save``; ``optimizers=False`` leaves the Adam states out (a checkpoint about half the size):
        such a model loads and predicts as it was saved, and training it again starts with fresh optimizer
        states. ``policy_only=True`` (for shipping) keeps the actors alone (with ``policy_average``, the
        running average that deterministic predictions fly), without optimizers, critics or target networks:
        the model loads and predicts exactly as saved, with freshly initialized critics (``critics_loaded`` is
        then False), so training it further relearns the values first.

        A save to a path is atomic: the zip is written to a temporary file beside it and renamed over
        ``path`` only once complete, so an interrupted or failed save leaves any earlier file as it was."""
        # saved with the model, so that load() expects the same entries
        self.save_optimizers = optimizers and not policy_only
        self.save_critics = not policy_only
        try:
            if isinstance(path, (str, os.PathLike)):
                final = pathlib.Path(path)
                if final.suffix == "":  # as SB3's save_to_zip_file names it
                    final = pathlib.Path(f"{final}.zip")
                with atomic_path(final) as tmp, open(tmp, "wb") as f:  # a file object: SB3 adds no suffix to it
                    super().save(f, exclude=exclude, include=include)
            else:
                super().save(path, exclude=exclude, include=include)
        finally:
            self.save_optimizers = True
            self.save_critics = True

    def save_replay_buffer(self, path: Any) -> None:
        """Save the replay buffer. To a ``.npz`` path (the default suffix): its arrays (:meth:`MultiAgentReplayBuffer.
        state_dict`), written atomically, which :meth:`load_replay_buffer` reads without unpickling anything. To a
        ``.pkl`` path or a file object: SB3's pickle."""
        if not isinstance(path, (str, os.PathLike)) or pathlib.Path(path).suffix == ".pkl":
            super().save_replay_buffer(path)
            return
        final = pathlib.Path(path)
        if final.suffix != ".npz":
            final = final.with_name(final.name + ".npz")
        with atomic_path(final) as tmp, open(tmp, "wb") as f:
            np.savez(f, **self.replay_buffer.state_dict())  # type: ignore[arg-type]

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True, trusted: bool = False) -> None:
        """Load a replay buffer saved by :meth:`save_replay_buffer`. An ``.npz`` is read as plain arrays, nothing
        unpickled. A pickle (``.pkl``, SB3's format) runs code on loading: it is refused unless ``trusted=True``.
        A buffer of another number of agents, copies, or observation or action size is a one-line error."""
        if isinstance(path, (str, os.PathLike)) and pathlib.Path(path).suffix not in (".npz", ".pkl"):
            npz = pathlib.Path(f"{path}.npz")  # where save_replay_buffer(path) wrote it
            path = npz if npz.is_file() or not pathlib.Path(f"{path}.pkl").is_file() else path
        if isinstance(path, (str, os.PathLike)) and pathlib.Path(path).suffix == ".npz":
            try:
                check_zip_sizes(path, self.replay_buffer.entry_limits())  # before anything is inflated
            except zipfile.BadZipFile as err:
                raise ValueError(f"{path} is not a replay buffer saved by MAT.save_replay_buffer (an .npz): {err}") from None
            try:
                with np.load(path, allow_pickle=False) as saved:
                    state = {key: saved[key] for key in saved.files}
            except (OSError, ValueError, zipfile.BadZipFile) as err:
                raise ValueError(f"{path} is not a replay buffer saved by MAT.save_replay_buffer (an .npz): {err}") from None
            try:
                self.replay_buffer.load_state_dict(state)
            except KeyError as err:
                raise ValueError(f"{path} is not a replay buffer saved by MAT.save_replay_buffer: it has no {err}") from None
            except ValueError as err:
                raise ValueError(f"{path}: {err}") from None
            return
        if not trusted:
            raise ValueError(
                f"{path} is a pickle, which runs code when loaded: allowed an .npz from MAT.save_replay_buffer, or "
                "trusted=True for a pickle you trust"
            )
        super().load_replay_buffer(path, truncate_last_traj=truncate_last_traj)
        buffer = self.replay_buffer
        shape = tuple(getattr(buffer, name, None) for name in ("num_agents", "agent_obs_dim", "num_copies"))
        expected = (self.num_agents, int(np.prod(self.observation_space.shape)), self.agent_layout.num_copies)  # type: ignore[arg-type]
        if shape != expected:
            raise ValueError(
                f"{path} holds a replay buffer of (agents, observation size, copies) {shape}: this model has {expected}"
            )

    def get_parameters(self) -> dict[str, dict]:
        params = super().get_parameters()
        if not getattr(self, "save_critics", True):
            # the deployed actors: the running average of the actors' weights when there is one (policy_average)
            source = "actor." if self.policy.actor_average is None else "actor_average."
            params["policy"] = {"actor." + k[len(source) :]: v for k, v in params["policy"].items() if k.startswith(source)}
        return params

    def set_parameters(self, load_path_or_dict: Any, exact_match: bool = True, device: th.device | str = "auto") -> None:
        """SB3's ``set_parameters``; a policy-only checkpoint (:meth:`save`) gets this model's own fresh critics
        and its actor as the actor target (and as the running average, with ``policy_average``)."""
        self.critics_loaded = True
        if isinstance(load_path_or_dict, dict) and not getattr(self, "save_critics", True):
            saved = load_path_or_dict["policy"]
            state = self.policy.state_dict()
            unknown = sorted(set(saved) - {k for k in state if k.startswith("actor.")})
            if unknown:
                raise ValueError(f"a policy-only checkpoint holds {unknown[:3]}: allowed only the actors' weights")
            state.update(saved)
            copies = ["actor_target."] + (["actor_average."] if self.policy.actor_average is not None else [])
            for copy in copies:
                state.update({copy + k[len("actor.") :]: v for k, v in saved.items()})
            load_path_or_dict = {**load_path_or_dict, "policy": state}
            self.save_critics = True
            self.critics_loaded = False
        super().set_parameters(load_path_or_dict, exact_match=exact_match, device=device)

    def _excluded_save_params(self) -> list[str]:
        # the layout is rebuilt from the env; the perturbed actors are drawn anew
        excluded = ["_team_returns", "critics_loaded", "agent_layout", "_parameter_noise", "_saturated", "_warned_saturation"]
        return [*super()._excluded_save_params(), *excluded]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        if not self.save_optimizers:
            return ["policy"], []
        return ["policy", "actor.optimizer", "critic.optimizer"], []


__all__ = ["SavingMixin"]
