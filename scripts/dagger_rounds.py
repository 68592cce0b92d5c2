"""How MAT's imitation of ROLLOUT moves with the DAgger rounds (no RL phase).

    python scripts/dagger_rounds.py --num-uavs 3 --rounds 15 [--preset demo]

Builds MAT with a preset (default: the default preset) and runs its demonstration recipe
(:func:`sb3_mat.uav.demonstrations.learn_from_demonstrations`) with ``--rounds`` DAgger rounds (the model
flies with N(0, noise), ROLLOUT labels, 1500 cloning updates), printing f^e, f^u, the UE energy and
the penalties of the deterministic policy (2 seeded episodes) after cloning and after every round,
then the stage the recipe keeps (the best validation return). One torch thread.
"""

from __future__ import annotations

import argparse

import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env
from sb3_mat.uav.demonstrations import learn_from_demonstrations
from sb3_mat.uav.episodes import run_episodes
from sb3_mat.uav.presets import get_preset, presets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-uavs", type=int, default=3, choices=range(1, 17), metavar="M", help="M (1..16)")
    with_demos = sorted(name for name, p in presets().items() if p.demonstrations is not None)
    parser.add_argument("--preset", default="demo", choices=with_demos, help="a preset with demonstrations (demo)")
    parser.add_argument("--rounds", type=int, default=None, help="DAgger rounds (>= 0; default the preset's)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the model, the envs and the noise")
    args = parser.parse_args()
    if args.rounds is not None and args.rounds < 0:
        parser.error(f"--rounds {args.rounds} is invalid: allowed an integer >= 0")
    th.set_num_threads(1)
    config = MecConfig(num_uavs=args.num_uavs)
    recipe = get_preset(args.preset)
    spec = dict(recipe.demonstrations or {})
    env = make_vec_env(recipe.num_envs, seed=args.seed, config=config)
    model = recipe.algorithm("MlpPolicy", env, seed=args.seed, **recipe.mat_kwargs(config))

    def report(stage: str, model: MAT) -> None:
        r = run_episodes(model, config, 2, seed=0, name="MAT")
        print(
            f"{stage:>10}: f^e {r.fairness_ue[:, -1].mean():.3f}  f^u {r.fairness_load[:, -1].mean():.3f}  "
            f"energy {r.total_energy.mean():.3f} J  penalties {r.penalties.sum(axis=1).mean():.1f}",
            flush=True,
        )

    if args.rounds is not None:
        spec["dagger_rounds"] = args.rounds
    outcome = learn_from_demonstrations(model, config, spec, seed=args.seed, callback=report)
    print(f"kept: {outcome['kept']} (validation return {outcome['validation'][outcome['kept']]['return']:.0f})")


if __name__ == "__main__":
    main()
