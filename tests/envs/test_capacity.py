"""Finite UAV capacity: the three offloading rules against a hand-solved slot, a brute-force optimum and eq. 31, and
the env's kernel against its numpy reference (sb3_mat.envs.matching)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.envs import matching as mt

# A slot solved by hand: 3 UEs, all nearest in energy to UAV 0, which has room for one (2 Hz each, capacity 3).
# Energy saved per Hz at UAV 0: UE 0 (10 - 1) / 2 = 4.5, UE 1 4.5, UE 2 (10 - 2) / 2 = 4.
HAND = dict(
    e_local=np.array([10.0, 10.0, 10.0]),
    local_ok=np.array([True, True, True]),
    e_tr=np.array([[1.0, 2.0], [1.0, 5.0], [2.0, 9.0]]),
    ok=np.ones((3, 2), bool),
    hz=np.array([[2.0, 1.0], [2.0, 1.0], [2.0, 1.0]]),
    capacity=np.array([3.0, 10.0]),
)


def test_the_three_rules_on_a_slot_solved_by_hand():
    # argmin: all ask UAV 0, which keeps UE 0 (4.5 per Hz, the tie to the lower index); UEs 1, 2 run locally: 1 + 10 + 10
    z, energy, asked, used = mt.decide("argmin", **HAND)
    assert z.tolist() == [1, 0, 0] and energy.sum() == 21.0
    assert asked.tolist() == [6.0, 0.0] and used.tolist() == [2.0, 0.0]
    # matching: UEs 1 and 2, turned down, ask UAV 1 next, which has room for both: 1 + 5 + 9
    z, energy, asked, used = mt.decide("matching", **HAND)
    assert z.tolist() == [1, 2, 2] and energy.sum() == 15.0 and used.tolist() == [2.0, 2.0]
    # optimal: UAV 0's one place goes to the UE that loses most elsewhere, UE 2 (9 - 2 = 7): 2 + 5 + 2
    z, energy, _, used = mt.decide("optimal", **HAND)
    assert z.tolist() == [2, 2, 1] and energy.sum() == 9.0 and used.tolist() == [2.0, 2.0]


def random_slot(rng: np.random.Generator, n: int, m: int, tight: float) -> dict[str, np.ndarray]:
    hz = rng.uniform(0.5, 2.0, (n, m))
    return dict(
        e_local=rng.uniform(1.0, 2.0, n),
        local_ok=rng.random(n) < 0.8,
        e_tr=rng.uniform(0.0, 2.5, (n, m)),
        ok=rng.random((n, m)) < 0.7,
        hz=hz,
        capacity=np.where(rng.random(m) < 0.2, np.inf, tight * rng.uniform(0.5, 3.0, m)),
    )


def brute_force(s: dict[str, np.ndarray]) -> float:
    """The least total energy over every assignment (local always allowed; a late local task costs more than any
    assignment without one), by enumeration."""
    n, m = s["e_tr"].shape
    late = 1e6
    best = np.inf
    for z in itertools.product(range(m + 1), repeat=n):
        z = np.array(z)
        if any(z[i] > 0 and not s["ok"][i, z[i] - 1] for i in range(n)):
            continue
        loads = [s["hz"][z == j + 1, j].sum() for j in range(m)]
        if any(loads[j] > s["capacity"][j] for j in range(m)):
            continue
        cost = sum(s["e_tr"][i, z[i] - 1] if z[i] else s["e_local"][i] + (0 if s["local_ok"][i] else late) for i in range(n))
        best = min(best, cost)
    return best


def total(z: np.ndarray, s: dict[str, np.ndarray]) -> float:
    late = np.where(s["local_ok"], 0.0, 1e6)
    uav = s["e_tr"][np.arange(len(z)), np.maximum(z - 1, 0)]
    return float(np.where(z > 0, uav, s["e_local"] + late).sum())


def test_optimal_equals_brute_force_and_no_rule_beats_it():
    rng = np.random.default_rng(0)
    for trial in range(60):
        n, m = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        s = random_slot(rng, n, m, tight=1.0)
        z = mt.optimal(**s)
        assert total(z, s) == pytest.approx(brute_force(s), rel=1e-12, abs=1e-12), trial
        for mode in ("argmin", "matching"):
            zr, *_, used = mt.decide(mode, **s)
            assert total(zr, s) >= total(z, s) - 1e-12 and (used <= s["capacity"]).all()


def test_with_unlimited_capacity_every_rule_is_eq_31():
    rng = np.random.default_rng(1)
    for _ in range(50):
        s = random_slot(rng, 12, 3, tight=1.0)
        s["capacity"] = np.full(3, np.inf)
        options = np.concatenate(
            (np.where(s["local_ok"], s["e_local"], np.inf)[:, None], np.where(s["ok"], s["e_tr"], np.inf)), 1
        )
        argmin = options.argmin(axis=1)  # eq. 31 written out: the option of least energy, local first on ties
        for mode in mt.OFFLOADING:
            assert mt.decide(mode, **s)[0].tolist() == argmin.tolist(), mode


def fly(config: MecConfig, backend: str, slots: int = 8, seed: int = 0) -> list[tuple]:
    env = uav_mec_v0.parallel_env(config=config, backend=backend)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(slots):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        out.append((obs, rewards, infos, env.positions.copy(), env.ue_positions.copy()))
    return out


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("mode", mt.OFFLOADING)
def test_the_env_at_a_capacity_never_reached_is_the_paper_slot_by_slot(backend, mode):
    paper = fly(MecConfig(num_uavs=3), "numpy" if mode == "optimal" else backend)  # "optimal" steps in numpy
    roomy = fly(MecConfig(num_uavs=3, uav_cpu_hz=1e15, offloading=mode), backend)
    for (obs_a, rew_a, inf_a, *_), (obs_b, rew_b, inf_b, *_) in zip(paper, roomy, strict=True):
        assert inf_a["uav_0"]["offload"].tolist() == inf_b["uav_0"]["offload"].tolist()
        assert inf_a["uav_0"]["energy"] == inf_b["uav_0"]["energy"] and rew_a == rew_b
        assert all(np.array_equal(obs_a[a], obs_b[a]) for a in obs_a)


def own_hz(config: MecConfig, ue_positions, positions, bits, cycles) -> tuple[np.ndarray, np.ndarray]:
    """f_{n,m} = F_n / (T^max - D_n / r_{n,m}) (eq. 32 with eq. 7's rate), computed here from the paper's symbols,
    and which options are feasible."""
    c = config
    rho = c.g0 * c.G0 / (10 ** (c.noise_dbm / 10) / 1000)
    r2 = ((ue_positions[:, None, :] - positions[None, :, :]) ** 2).sum(-1)
    rate = c.bandwidth * np.log2(1 + rho * c.tx_power / (c.altitude**2 + r2))
    t_tr = bits[:, None] / rate
    return cycles[:, None] / (c.slot_duration - t_tr), (np.sqrt(r2) <= c.coverage_radius) & (t_tr < c.slot_duration)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    m=st.integers(1, 4),
    n=st.integers(1, 30),
    share=st.floats(0.05, 2.0),
    mode=st.sampled_from(["argmin", "matching"]),
    seed=st.integers(0, 2**16),
)
def test_no_uav_is_ever_given_more_than_its_capacity_and_the_backends_agree(m, n, share, mode, seed):
    capacity = share * 25e6 * n / (4 * m)  # a UE asks about 25 MHz, and a UAV covers about N / 4 of them at most
    config = MecConfig(num_uavs=m, num_ues=n, uav_cpu_hz=capacity, offloading=mode, obs_uav_load=True)
    runs = {backend: fly(config, backend, slots=5, seed=seed) for backend in ("numba", "numpy")}
    for (obs_a, rew_a, inf_a, positions, ues), (obs_b, rew_b, inf_b, *_) in zip(*runs.values(), strict=True):
        z = inf_a["uav_0"]["offload"]
        assert z.tolist() == inf_b["uav_0"]["offload"].tolist()
        hz, ok = own_hz(config, ues, positions, inf_a["uav_0"]["task_bits"], inf_a["uav_0"]["task_cycles"])
        for j in range(m):
            mine = z == j + 1
            assert ok[mine, j].all()
            given_hz = hz[mine, j].sum()
            assert given_hz <= capacity * (1 + 1e-12)
            assert inf_a[f"uav_{j}"]["cpu_hz"] == pytest.approx(given_hz, rel=1e-9)
            assert inf_b[f"uav_{j}"]["cpu_hz"] == pytest.approx(given_hz, rel=1e-9)
        assert rew_a == pytest.approx(rew_b, rel=1e-9)
        assert all(np.allclose(obs_a[a], obs_b[a], atol=1e-6) for a in obs_a)


def test_the_load_entry_is_what_the_ues_asked_against_capacity():
    capacity = 1e8
    limited = MecConfig(num_uavs=3, uav_cpu_hz=capacity, offloading="matching", obs_uav_load=True)
    free = fly(MecConfig(num_uavs=3), "numba")  # the same moves and tasks: eq. 31's choices are what the UEs ask
    turned_down = 0
    for (obs, _, infos, positions, ues), (_, _, infos_free, *_) in zip(fly(limited, "numba"), free, strict=True):
        turned_down += int((infos_free["uav_0"]["offload"] > 0).sum() - (infos["uav_0"]["offload"] > 0).sum())
        first = infos_free["uav_0"]["offload"]
        hz, _ = own_hz(limited, ues, positions, infos["uav_0"]["task_bits"], infos["uav_0"]["task_cycles"])
        for j in range(3):
            asked = hz[first == j + 1, j].sum()
            assert obs[f"uav_{j}"][-1] == pytest.approx(asked / (asked + capacity), rel=1e-6)
    assert turned_down > 0  # the capacity binds in this flight
    env = uav_mec_v0.parallel_env(config=limited)
    assert env.reset(seed=0)[0]["uav_0"][-1] == 0.0 and env.observation_space("uav_0").shape[0] == 58  # 57 + 1


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"uav_cpu_hz": [1e8, 2e8]}, "MecConfig.uav_cpu_hz=[100000000.0, 200000000.0] is invalid: allowed None, or one or 3"),
        ({"uav_cpu_hz": -1.0}, "MecConfig.uav_cpu_hz=-1.0 is invalid"),
        (
            {"offloading": "auction"},
            "MecConfig.offloading='auction' is invalid: allowed one of ('argmin', 'matching', 'optimal')",
        ),
        ({"obs_uav_load": True}, "MecConfig.obs_uav_load=True is invalid: allowed False when uav_cpu_hz=None"),
    ],
)
def test_bad_capacity_fields_are_one_line_errors(fields, message):
    with pytest.raises(ValueError) as err:
        MecConfig(num_uavs=3, **fields)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_capacity_per_uav_and_a_round_trip_through_dicts():
    config = MecConfig(num_uavs=3, uav_cpu_hz=[1e8, 2e8, 3e8])
    assert config.capacity.tolist() == [1e8, 2e8, 3e8] and MecConfig.from_dict(config.to_dict()) == config
    assert MecConfig(num_uavs=3).capacity.tolist() == [np.inf] * 3
