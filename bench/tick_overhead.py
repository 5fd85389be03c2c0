"""Per-node tick cost: our runner against bare ``py_trees.trees.BehaviourTree.tick()``.

Two shapes, every node ticked on every tick (non-memory Sequences whose last leaf keeps running):
a Sequence of 100 leaves and a complete binary tree of 2047 nodes, each written once with py_trees' nodes
(Sequence memory false, Succeed) and once with BehaviorTree.CPP's built-ins (ReactiveSequence,
AlwaysSuccess: bt.nodes), against the same bare py_trees tree. The baseline is the same shape built
from py_trees' own ``Success``/``Running`` behaviours and ticked by ``BehaviourTree.tick()``. Ours is the
same shape written as a tree file, loaded, validated and built by ``bt``, ticked by :class:`bt.runner.Runner`
in ``world: none`` with the trace off and on. All in one run; medians of several rounds; ratios printed. Times are the process's CPU time
(``time.process_time``), so other programs sharing the machine's cores do not enter the ratios.

Run: ``python bench/tick_overhead.py [--ticks N] [--rounds R]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import py_trees
import yaml

from bt.registry import default_registry
from bt.runner import Runner
from bt.spec import Loader


def bare_sequence(n: int) -> py_trees.behaviour.Behaviour:
    children = [py_trees.behaviours.Success(name=f"s{i}") for i in range(n - 1)]
    children.append(py_trees.behaviours.Running(name="run"))
    return py_trees.composites.Sequence(name="root", memory=False, children=children)


def bare_binary(depth: int, path: str = "r") -> py_trees.behaviour.Behaviour:
    if depth == 0:
        if set(path[1:]) <= {"1"}:  # the right-most leaf keeps the tree running
            return py_trees.behaviours.Running(name=path)
        return py_trees.behaviours.Success(name=path)
    return py_trees.composites.Sequence(
        name=path,
        memory=False,
        children=[bare_binary(depth - 1, path + "0"), bare_binary(depth - 1, path + "1")],
    )


def _composite(btcpp: bool, children: list) -> dict:
    # BT.CPP's ReactiveSequence has the semantics of py_trees' Sequence(memory=False): every child each tick.
    if btcpp:
        return {"ReactiveSequence": {"children": children}}
    return {"Sequence": {"memory": False, "children": children}}


def yaml_sequence(n: int, btcpp: bool = False) -> dict:
    children = ["AlwaysSuccess" if btcpp else "Succeed"] * (n - 1) + ["Running"]
    return _composite(btcpp, children)


def yaml_binary(depth: int, path: str = "r", btcpp: bool = False) -> dict | str:
    if depth == 0:
        return "Running" if set(path[1:]) <= {"1"} else ("AlwaysSuccess" if btcpp else "Succeed")
    return _composite(btcpp, [yaml_binary(depth - 1, path + "0", btcpp), yaml_binary(depth - 1, path + "1", btcpp)])


def count_nodes(root: py_trees.behaviour.Behaviour) -> int:
    return sum(1 for _ in root.iterate())


def time_bare(root: py_trees.behaviour.Behaviour, ticks: int) -> float:
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup()
    tree.tick()
    start = time.process_time()
    for _ in range(ticks):
        tree.tick()
    return (time.process_time() - start) / ticks


def time_ours(tree: dict | str, ticks: int, trace: bool, workdir: str) -> tuple[float, int]:
    scenario_path = os.path.join(workdir, "bench.yaml")
    with open(scenario_path, "w") as handle:
        yaml.safe_dump(
            {"world": {"scene": "none", "max_sim_time": 1.0e9}, "agents": {"bench": {"tree": tree}}}, handle
        )
    scenario = Loader(default_registry(), check_world=False).load_scenario(scenario_path)
    runner = Runner(scenario, trace_path=os.path.join(workdir, "trace.jsonl") if trace else None)
    runner.setup()
    runner.tick()
    start = time.process_time()
    for _ in range(ticks):
        runner.tick()
    elapsed = (time.process_time() - start) / ticks
    nodes = len(runner.trees[0].nodes)
    runner.close()
    return elapsed, nodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    shapes = [
        ("sequence-100", bare_sequence(100), yaml_sequence(100), 1.0),
        ("binary-2047", bare_binary(10), yaml_binary(10), 0.1),
        # the same shapes from BehaviorTree.CPP's built-ins (bt.nodes): ReactiveSequence and AlwaysSuccess
        ("btcpp-seq-100", bare_sequence(100), yaml_sequence(100, btcpp=True), 1.0),
        ("btcpp-bin-2047", bare_binary(10), yaml_binary(10, btcpp=True), 0.1),
    ]
    print(
        f"{'shape':<14}{'nodes':>7}{'bare us/node':>15}{'ours off':>12}{'ratio':>8}{'ours on':>12}{'ratio':>8}"
    )
    with tempfile.TemporaryDirectory() as workdir:
        for name, bare_root, tree, scale in shapes:
            ticks = max(10, int(args.ticks * scale))
            nodes = count_nodes(bare_root)
            bare, off, on = [], [], []
            for _ in range(args.rounds):
                bare.append(time_bare(bare_root, ticks) / nodes)
                t_off, n_off = time_ours(tree, ticks, False, workdir)
                t_on, _ = time_ours(tree, ticks, True, workdir)
                assert n_off == nodes, (n_off, nodes)
                off.append(t_off / nodes)
                on.append(t_on / nodes)
            b, o, n = statistics.median(bare), statistics.median(off), statistics.median(on)
            print(
                f"{name:<14}{nodes:>7}{b * 1e6:>15.3f}{o * 1e6:>12.3f}{o / b:>8.3f}{n * 1e6:>12.3f}{n / b:>8.3f}"
            )
    print("goal: ratio <= 1.05 with the trace off, <= 1.3 with the trace on")


if __name__ == "__main__":
    main()
