"""Barrier release latency between agent processes over Zenoh on loopback, against the in-process hub.

For 2, 3 and 8 agents, every round each agent engages and arrives at one start barrier, then asks its hub
to resolve. The *release latency* of a party is the wall time from the last party's arrival (the moment the
last process handed its arrival to its hub) to the moment this party's hub reports the barrier released.

- ``local``: :class:`bt.sync.LocalBarrierHub`, every agent in this process (the runner's default): the
  time from the last ``arrive`` to the end of ``resolve``.
- ``zenoh``: one process per agent, :class:`bt.distributed.ZenohBarrierHub` on the shared sim clock (the
  lockstep the runner uses with ``--processes``), Zenoh peers on 127.0.0.1 in a full mesh, no router, no
  multicast scouting. A round is one shared tick: the last state reaches the coordinator, which decides
  and publishes the next tick; each party adopts it. Process clocks are ``time.perf_counter`` (Linux
  CLOCK_MONOTONIC, the same for every process of the machine).

Figures depend on the machine's load; this one is shared by several engineers (2 cores), so 8 processes
contend for the CPU with each other and with everything else.

    nice -n 10 python bench/distributed.py --rounds 300
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bt.clock import SimClock  # noqa: E402
from bt.sync import LocalBarrierHub, SyncMode  # noqa: E402

WARMUP = 20


def local_latencies(n_agents: int, rounds: int) -> list[float]:
    """Seconds from the last arrival to the end of resolve(), per round, all agents in one hub."""
    agents = [f"a{i}" for i in range(n_agents)]
    hub = LocalBarrierHub()
    hub.declare("b", frozenset(agents), SyncMode.START)
    clock = SimClock(1000)
    latencies = []
    for round_index in range(rounds + WARMUP):
        tickets = [hub.engage("b", a) for a in agents]
        for ticket in tickets[:-1]:
            hub.arrive(ticket, clock.now, None)
        last = time.perf_counter()
        hub.arrive(tickets[-1], clock.now, None)
        hub.resolve(clock.now)
        done = time.perf_counter()
        assert all(hub.outcome(t) is not None and hub.outcome(t).released for t in tickets)
        hub.drain_events()
        clock.advance(1)
        if round_index >= WARMUP:
            latencies.append(done - last)
    return latencies


def worker(index: int, n_agents: int, ports: list[int], run_id: str, rounds: int, out: str) -> None:
    """One agent's process: engage, arrive, resolve (blocks until the shared tick moves), record times."""
    from bt.distributed import ZenohBarrierHub, open_session

    agents = [f"a{i}" for i in range(n_agents)]
    me = agents[index]
    others = [f"tcp/127.0.0.1:{p}" for i, p in enumerate(ports) if i != index]
    hub = ZenohBarrierHub(open_session([f"tcp/127.0.0.1:{ports[index]}"], others, 2.0), run_id, me, agents,
                          clock="sim", join_timeout=60.0)
    hub.declare("b", frozenset(agents), SyncMode.START)
    clock = SimClock(1000)
    hub.bind_clock(clock)
    records = []
    try:
        for _ in range(rounds + WARMUP):
            ticket = hub.engage("b", me)
            arrived = time.perf_counter()
            hub.arrive(ticket, clock.now, None)
            hub.resolve(clock.now)
            seen = time.perf_counter()
            outcome = hub.outcome(ticket)
            assert outcome is not None and outcome.released, outcome
            hub.drain_events()
            clock.advance(1)
            records.append([ticket.generation, arrived, seen])
    finally:
        hub.close()
    Path(out).write_text(json.dumps(records))


def zenoh_latencies(n_agents: int, rounds: int) -> list[float]:
    """Per party and round: seconds from the last party's arrival to this party seeing the release."""
    from bt.distributed import free_loopback_ports

    ports = free_loopback_ports(n_agents)
    run_id = f"bench-{os.getpid()}-{n_agents}"
    with tempfile.TemporaryDirectory(prefix="bt-bench-distributed-") as directory:
        outs = [os.path.join(directory, f"a{i}.json") for i in range(n_agents)]
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
        processes = [
            subprocess.Popen([sys.executable, __file__, "--worker", str(i), "--agents", str(n_agents),
                              "--ports", ",".join(map(str, ports)), "--run-id", run_id, "--rounds", str(rounds),
                              "--out", outs[i]], env=env)
            for i in range(n_agents)
        ]
        for process in processes:
            if process.wait(timeout=600) != 0:
                raise RuntimeError(f"a worker exited with {process.returncode}")
        per_agent = [json.loads(Path(out).read_text()) for out in outs]
    by_generation: dict[int, list[tuple[float, float]]] = {}
    for records in per_agent:
        for generation, arrived, seen in records:
            by_generation.setdefault(generation, []).append((arrived, seen))
    latencies = []
    for generation in sorted(by_generation)[WARMUP:]:
        entries = by_generation[generation]
        assert len(entries) == n_agents, f"generation {generation}: {len(entries)} of {n_agents} parties"
        last_arrival = max(arrived for arrived, _ in entries)
        latencies.extend(seen - last_arrival for _, seen in entries)
    return latencies


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=300, help="measured rounds per agent count")
    parser.add_argument("--agents-list", default="2,3,8", help="agent counts to measure")
    parser.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--agents", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--ports", default="", help=argparse.SUPPRESS)
    parser.add_argument("--run-id", default="", help=argparse.SUPPRESS)
    parser.add_argument("--out", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.worker, args.agents, [int(p) for p in args.ports.split(",")], args.run_id, args.rounds, args.out)
        return 0
    print(f"barrier release latency, {args.rounds} rounds per row (after {WARMUP} warm-up rounds); "
          "zenoh: one process per agent on loopback, shared sim clock")
    print(f"{'agents':>6} | {'local median':>12} | {'local p99':>10} | {'zenoh median':>12} | {'zenoh p99':>10} "
          f"| {'median ratio':>12}")
    print("-" * 80)
    for n_agents in [int(n) for n in args.agents_list.split(",")]:
        local = local_latencies(n_agents, args.rounds)
        remote = zenoh_latencies(n_agents, args.rounds)
        local_median, local_p99 = statistics.median(local), float(np.percentile(local, 99))
        remote_median, remote_p99 = statistics.median(remote), float(np.percentile(remote, 99))
        print(f"{n_agents:>6} | {local_median * 1e6:>9.1f} us | {local_p99 * 1e6:>7.1f} us | "
              f"{remote_median * 1e3:>9.2f} ms | {remote_p99 * 1e3:>7.2f} ms | {remote_median / local_median:>11.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
