"""torch.compile of MAT's batched networks against eager PyTorch: one update's forward, backward and Adam step of the
`mat` preset's critic ([128, 128], layer norm, twin critics of 3 agents: 6 members, batch 128, the joint state and
action; its reach inputs left out) and its shared actor ([256, 256], the 3 agents' rows stacked), timed alternately
in one process.

    python scripts/bench_compile.py [--threads 1] [--repeats 200]

Prints the median milliseconds of each and the ratio compiled / eager (below 1: compile is faster). The first calls of
the compiled module (its compilation) are left out of the timing and reported apart.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch as th

from sb3_mat.policies.networks import BatchedMLP


def step_fn(net: th.nn.Module, optim: th.optim.Optimizer, x: th.Tensor, side: th.Tensor | None) -> None:
    optim.zero_grad(set_to_none=True)
    out = net(x, side) if side is not None else net(x)
    out.square().mean().backward()
    optim.step()


def bench(name: str, make: callable, inputs: tuple, repeats: int) -> None:  # type: ignore[valid-type]
    th.manual_seed(0)
    eager = make()
    compiled_net = make()
    compiled_net.load_state_dict(eager.state_dict())
    compiled = th.compile(compiled_net)
    opts = {"eager": th.optim.Adam(eager.parameters(), 1e-3), "compiled": th.optim.Adam(compiled_net.parameters(), 1e-3)}
    nets = {"eager": eager, "compiled": compiled}
    start = time.perf_counter()
    for _ in range(3):
        step_fn(compiled, opts["compiled"], *inputs)
    warmup = time.perf_counter() - start
    for _ in range(10):
        step_fn(eager, opts["eager"], *inputs)
    times: dict[str, list[float]] = {"eager": [], "compiled": []}
    for _ in range(repeats):
        for kind in ("eager", "compiled"):
            t0 = time.perf_counter()
            step_fn(nets[kind], opts[kind], *inputs)
            times[kind].append(time.perf_counter() - t0)
    e, c = (statistics.median(times[k]) * 1e3 for k in ("eager", "compiled"))
    print(f"| {name} | {e:.2f} | {c:.2f} | {c / e:.2f} | {warmup:.0f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    m, batch, state, obs = 3, 128, 384, 128  # the mat preset at M = 3: its joint state and each UAV's view
    critic_in = th.randn(2 * m, batch, state)
    critic_side = th.randn(2 * m, batch, 2 * m)
    actor_in = th.randn(1, m * batch, obs)
    print(f"torch {th.__version__}, {args.threads} thread(s), median of {args.repeats} alternated steps\n")
    print("| network | eager (ms) | compiled (ms) | compiled / eager | compile time (s) |")
    print("|---|---|---|---|---|")
    bench(
        "twin critics, 6 members, [128, 128], layer norm",
        lambda: BatchedMLP(2 * m, state, [128, 128], 1, side_dim=2 * m, layer_norm=True),
        (critic_in, critic_side),
        args.repeats,
    )
    bench(
        "shared actor, 384 rows, [256, 256], tanh",
        lambda: BatchedMLP(1, obs, [256, 256], 2, squash=True),
        (actor_in, None),
        args.repeats,
    )


if __name__ == "__main__":
    main()
