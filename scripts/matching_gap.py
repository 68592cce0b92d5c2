"""How far ``offloading="argmin"`` and ``"matching"`` fall from the optimal assignment under finite UAV capacity.

    python scripts/matching_gap.py --slots 1000 --num-uavs 3 --num-uavs 4

Each slot is drawn at random: a UE layout, the UAVs anywhere in the area, and the UEs' tasks, in the paper's
scenario otherwise. The capacities are multiples of a mean slot's demand of one UAV's UEs (the Hz the UEs that
offload to it ask for under eq. 31, averaged over the slots and the UAVs). Per M and capacity it prints the mean and
largest gap of the total UE energy to the optimum (``"optimal"``, HiGHS), the share of the optimum's energy saving
(against every UE local) each rule loses, the share of slots it solves optimally, the share of tasks offloaded and
its time per slot.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit
from tqdm import tqdm

from sb3_mat.envs import matching
from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig


@njit(cache=True)
def _assign(*args):  # the kernel's compiled deferred acceptance (the same function the env's kernel calls)
    matching.assign(*args)


def random_slot(config: MecConfig, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """The inputs of :func:`sb3_mat.envs.matching.decide` for one random slot."""
    c = config
    ues = rng.uniform(0.0, c.side_length, (c.num_ues, 2))
    uavs = rng.uniform(0.0, c.side_length, (c.num_uavs, 2))
    bits = 1000.0 * rng.uniform(*c.task_kbits, c.num_ues)
    cycles = bits * rng.uniform(*c.cycles_per_bit, c.num_ues)
    rho = sm.snr_coefficient(c.g0, c.G0, c.noise_dbm)
    options = sm.slot_options(c, rho, ues, uavs, bits, cycles)
    with np.errstate(divide="ignore", invalid="ignore"):
        hz = sm.uav_cpu_allocation(cycles, options[3], c.slot_duration)
    return (*sm.decision_inputs(c, options), hz)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--slots", type=int, default=1000, help="random slots per M and capacity")
    parser.add_argument("--num-uavs", type=int, action="append", help="M (repeat; default 3 and 4)")
    parser.add_argument("--capacities", type=float, nargs="+", default=[4.0, 2.0, 1.0, 0.5], help="x a mean demand")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| M | capacity (x demand, MHz) | rule | mean gap | largest gap | saving lost | optimal in | offloaded | time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m in args.num_uavs or [3, 4]:
        config = MecConfig(num_uavs=m)
        rng = np.random.default_rng(args.seed)
        slots = [random_slot(config, rng) for _ in range(args.slots)]
        unlimited = np.full(m, np.inf)
        demand = np.mean([matching.decide("argmin", *s, unlimited)[2].sum() / m for s in slots])
        local = np.array([np.where(s[1], s[0], np.inf).sum() for s in slots])  # every UE local: no saving
        _assign(*slots[0], unlimited, 1, np.zeros(config.num_ues, np.int64), np.zeros(m), np.zeros(m))  # compile
        for factor in args.capacities:
            capacity = np.full(m, factor * demand)
            energy: dict[str, list[float]] = {"argmin": [], "matching": [], "optimal": []}
            offloaded: dict[str, list[float]] = {k: [] for k in energy}
            seconds = dict.fromkeys(energy, 0.0)
            for mode in energy:  # one rule at a time over all slots: HiGHS's threads do not slow the others' timing
                for s in tqdm(slots, desc=f"M={m}, {factor:g}x, {mode}", leave=False, disable=None):
                    start = time.perf_counter()
                    if mode == "optimal":
                        z = matching.optimal(*s, capacity)
                    else:
                        z, asked, used = np.zeros(config.num_ues, np.int64), np.zeros(m), np.zeros(m)
                        rounds = 1 if mode == "argmin" else config.num_ues * m
                        _assign(*s, capacity, rounds, z, asked, used)
                    seconds[mode] += time.perf_counter() - start
                    energy[mode].append(float(matching.energies(z, s[0], s[1], s[2]).sum()))
                    offloaded[mode].append(float((z > 0).mean()))
            best = np.asarray(energy["optimal"])
            for mode in energy:
                gap = np.asarray(energy[mode]) / best - 1.0
                lost = 1.0 - (local - np.asarray(energy[mode])).sum() / (local - best).sum()  # of the optimum's saving
                print(
                    f"| {m} | {factor:g} ({factor * demand / 1e6:.0f}) | {mode} | {100 * gap.mean():.3f}% | "
                    f"{100 * gap.max():.2f}% | {100 * lost:.1f}% | {100 * np.mean(gap <= 1e-9):.1f}% | "
                    f"{100 * np.mean(offloaded[mode]):.1f}% | {1e6 * seconds[mode] / len(slots):.0f} us |"
                )


if __name__ == "__main__":
    main()
