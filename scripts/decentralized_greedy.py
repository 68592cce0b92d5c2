"""GREEDY's rule restricted to what one UAV sees, on the held-out layouts: how much of GREEDY's level a decentralized
policy can reach by that rule.

GREEDY (:class:`sb3_mat.baselines.GreedyPlanner`) is centralized: its UAVs choose in turn, each knowing the points
the earlier ones chose this slot. Here each UAV scores the same candidates with the same weights over its ``--view``
nearest UEs only, counting the UEs the other UAVs cover where they are now as covered and keeping its separation
from where they are now; with ``at once`` every UAV chooses from the slot's start positions (what a decentralized
UAV can know), ``in turn`` as GREEDY does. One episode on each held-out layout, the energy against RANDOM's on the
same layout (docs/experiments.md, "What a decentralized UAV can reach").

    python scripts/decentralized_greedy.py --layouts 20
"""

from __future__ import annotations

import argparse

import numpy as np

from sb3_mat.baselines import GreedyPlanner, make_baseline
from sb3_mat.envs import MecConfig
from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, mean_ci, run_layouts
from sb3_mat.experiments import paper_view


class SeenGreedy(GreedyPlanner):
    """GREEDY over each UAV's ``view`` nearest UEs, the UAVs choosing all at once (``at_once``) or in turn; at once
    and with ``anticipate``, each takes the others to repeat their last move (where they will be, guessed from what
    it sees: their positions now and a slot ago). One episode per instance (it keeps the last positions)."""

    name = "GREEDY (seen)"

    def __init__(self, *args, view: int = 24, at_once: bool = True, anticipate: bool = False, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.view, self.at_once, self.anticipate = view, at_once, anticipate
        self._last: np.ndarray | None = None

    def plan_batch(self, positions, served, first=0, taken=None, covered=None):
        c = self.config
        b, m_all = positions.shape[:2]
        weights = (1.0 + served) ** -self.fairness  # (B, N)
        points = positions.copy()
        rows = np.arange(b)
        now = np.linalg.norm(self.ue_positions[None, None] - positions[:, :, None], axis=-1)  # (B, M, N)
        guess = positions
        if self.anticipate and self._last is not None and self._last.shape == positions.shape:
            guess = np.clip(2 * positions - self._last, 0.0, c.side_length)  # the last move repeated
        self._last = positions.copy()
        for m in range(m_all):
            # at once: the others where they are now (or will be, guessed); in turn: the points chosen before this one
            others = guess[:, [j for j in range(m_all) if j != m]] if self.at_once else points[:, :m]
            near = np.linalg.norm(self.ue_positions[None, None] - others[:, :, None], axis=-1)
            cover = (near <= c.coverage_radius).any(axis=1)  # (B, N): covered by another UAV
            seen = np.zeros((b, c.num_ues), dtype=bool)
            seen[rows[:, None], np.argsort(now[:, m], axis=1)[:, : self.view]] = True
            points[:, m] = self.choose(positions[:, m], np.where(cover | ~seen, 0.0, weights), others)[0]
        return points, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--layouts", type=int, default=20, help="how many held-out layouts (at most 20)")
    parser.add_argument("--num-uavs", type=int, default=3, help="M")
    parser.add_argument("--view", type=int, default=24, help="the UEs a UAV sees (its nearest)")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    if args.num_uavs < 1 or args.view < 1:
        parser.error("--num-uavs and --view must be >= 1")
    config = paper_view(MecConfig(num_uavs=args.num_uavs, ue_layout="random"))
    seeds = HELDOUT_LAYOUT_SEEDS[: args.layouts]
    random_runs = run_layouts(lambda ues: make_baseline("RANDOM", config, ues, seed=0), config, seeds)
    reference = np.array([r.total_energy[0] for r in random_runs])
    view = args.view
    rules = {
        "GREEDY (in turn, every UE)": lambda ues: make_baseline("GREEDY", config, ues, seed=0),
        f"GREEDY over the {view} nearest UEs, in turn": lambda ues: SeenGreedy(config, ues, view=view, at_once=False),
        f"GREEDY over the {view} nearest UEs, all at once": lambda ues: SeenGreedy(config, ues, view=view),
        "GREEDY over every UE, all at once": lambda ues: SeenGreedy(config, ues, view=config.num_ues),
        f"GREEDY over the {view} nearest UEs, all at once, the others' last moves repeated": lambda ues: SeenGreedy(
            config, ues, view=view, anticipate=True
        ),
    }
    print(f"| {args.layouts} held-out layouts, M = {args.num_uavs} | f^e at T | f^u | energy / RANDOM | serves per UE |")
    print("|---|---|---|---|---|")
    for label, make in rules.items():
        results = run_layouts(make, config, seeds)
        fe = mean_ci(np.array([r.fairness_ue[0, -1] for r in results]))
        energy = mean_ci(np.array([r.total_energy[0] for r in results]) / reference)
        fu = np.mean([r.fairness_load[0, -1] for r in results])
        serves = np.mean([r.served[0].mean() for r in results])
        row = f"| {label} | {fe[0]:.3f} ± {fe[1]:.3f} | {fu:.3f} | {energy[0]:.3f} ± {energy[1]:.3f} | {serves:.2f} |"
        print(row, flush=True)


if __name__ == "__main__":
    main()
