"""Benchmark: exact writhe matrix and batched entanglement scoring.

Run: ``/work/venv/bin/python bench/writhe.py`` (``--quick`` for fewer repeats).

1. GLI of two closed N-gons, N = 16, 64, 256, 1024: our vectorised ``writhe_matrix`` (full T, then
   summed) against topoly's C ``c_gln`` (a scalar only; closed by repeating the first vertex, input
   lists prepared outside the timing) and a plain per-pair Python loop of the same K&L formula.
   Medians over repeats, ratios against ours, and the largest difference of the GLI values.
   The Python loop is timed on a slice of rows at N = 1024 and scaled to the full matrix (marked).
2. Batched scoring: K = 1000 candidate 10-segment chains against a 40-segment loop (eq. (4),
   ``score_candidates``), with and without a 10-segment partner chain, against calling
   ``writhe_matrix`` once per candidate. Rates in configurations per second.

Goals: >= 1.5x topoly at N >= 256; >= 20,000 configurations/s. The machine is shared: figures are
noisy when other jobs run.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from skills.topology.scoring import EntanglementWeights, score_candidates  # noqa: E402
from skills.topology.writhe import writhe_matrix, writhe_matrix_batch  # noqa: E402

try:
    from topoly.topoly_gln import c_gln
except ImportError:  # topoly is a bench-only baseline
    c_gln = None


def median_seconds(function: Callable[[], object], repeats: int) -> float:
    function()  # warm-up
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def linked_curves(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two closed, wobbly, linked curves of ``count`` vertices each."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    a = np.column_stack([np.cos(t), np.sin(t), 0.1 * np.sin(3 * t)]) + rng.normal(scale=0.01, size=(count, 3))
    b = np.column_stack([1.0 + np.cos(t), 0.1 * np.sin(5 * t), np.sin(t)]) + rng.normal(
        scale=0.01, size=(count, 3)
    )
    return a, b


def python_pair_gli(p1, p2, p3, p4) -> float:
    """Klenin & Langowski method 1a for one segment pair, plain Python floats."""

    def sub(u, v):
        return (u[0] - v[0], u[1] - v[1], u[2] - v[2])

    def cross(u, v):
        return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    def unit(u):
        length = math.sqrt(dot(u, u))
        return (0.0, 0.0, 0.0) if length < 1e-15 else (u[0] / length, u[1] / length, u[2] / length)

    r13, r14, r23, r24 = sub(p3, p1), sub(p4, p1), sub(p3, p2), sub(p4, p2)
    normals = [unit(cross(r13, r14)), unit(cross(r14, r24)), unit(cross(r24, r23)), unit(cross(r23, r13))]
    omega = sum(math.asin(max(-1.0, min(1.0, dot(normals[k], normals[(k + 1) % 4])))) for k in range(4))
    triple = dot(cross(sub(p4, p3), sub(p2, p1)), r13)
    return 0.0 if triple == 0.0 else math.copysign(omega, triple) / (4.0 * math.pi)


def python_loop_gli(a: np.ndarray, b: np.ndarray, rows: int | None = None) -> float:
    closed_a = [tuple(v) for v in np.concatenate([a, a[:1]])]
    closed_b = [tuple(v) for v in np.concatenate([b, b[:1]])]
    total = 0.0
    for i in range(len(closed_a) - 1 if rows is None else rows):
        for j in range(len(closed_b) - 1):
            total += python_pair_gli(closed_a[i], closed_a[i + 1], closed_b[j], closed_b[j + 1])
    return total


def bench_gli(quick: bool) -> None:
    print("GLI of two closed N-gons (full writhe matrix for ours), median ms")
    header = f"{'N':>5} {'ours':>9} {'topoly c_gln':>13} {'python loop':>13} {'topoly/ours':>12} {'python/ours':>12} {'|dGLI| topoly':>14}"
    print(header)
    print("-" * len(header))
    if c_gln is None:
        print("(topoly not installed: its column is skipped; pip install topoly to compare)")
    for count in (16, 64, 256, 1024):
        a, b = linked_curves(count)
        repeats = {16: 201, 64: 51, 256: 15, 1024: 5}[count] // (3 if quick else 1) or 1
        ours_value = float(writhe_matrix(a, b, closed_a=True, closed_b=True).sum())
        ours = median_seconds(
            lambda a=a, b=b: writhe_matrix(a, b, closed_a=True, closed_b=True).sum(), repeats
        )
        if c_gln is not None:
            arc_a = [[i, *map(float, v)] for i, v in enumerate(np.concatenate([a, a[:1]]))]
            arc_b = [[i, *map(float, v)] for i, v in enumerate(np.concatenate([b, b[:1]]))]
            topoly_value = c_gln(arc_a, arc_b, -1, -1, -1, -1)
            topoly = median_seconds(
                lambda arc_a=arc_a, arc_b=arc_b: c_gln(arc_a, arc_b, -1, -1, -1, -1), repeats
            )
            topoly_text = f"{topoly * 1e3:13.3f}"
            ratio_topoly = f"{topoly / ours:11.2f}x"
            difference = f"{abs(topoly_value - ours_value):14.2e}"
        else:
            topoly_text, ratio_topoly, difference = f"{'skipped':>13}", f"{'-':>12}", f"{'-':>14}"
        if count <= 256:
            python_seconds = median_seconds(lambda a=a, b=b: python_loop_gli(a, b), 1 if count == 256 else 3)
            python_text = f"{python_seconds * 1e3:13.1f}"
            python_value = python_loop_gli(a, b) if count <= 64 else None
        else:
            rows = 32
            python_seconds = median_seconds(
                lambda a=a, b=b, rows=rows: python_loop_gli(a, b, rows=rows), 1
            ) * (count / rows)
            python_text = f"{python_seconds * 1e3:12.0f}*"
            python_value = None
        if python_value is not None:
            assert abs(python_value - ours_value) < 1e-9, (python_value, ours_value)
        print(
            f"{count:>5} {ours * 1e3:9.3f} {topoly_text} {python_text} {ratio_topoly} {python_seconds / ours:11.0f}x {difference}"
        )
    print("* python loop timed on 32 rows and scaled to the full matrix\n")


def hook_chains(count: int, segments: int, rng: np.random.Generator) -> np.ndarray:
    """K random arm-like chains reaching through the loop region."""
    steps = rng.normal(scale=0.03, size=(count, segments, 3)) + np.array([0.0, 0.04, 0.0])
    start = np.array([0.0, -0.2, 0.3]) + rng.normal(scale=0.02, size=(count, 1, 3))
    return np.concatenate([start, start + np.cumsum(steps, axis=1)], axis=1)


def bench_scoring(quick: bool) -> None:
    rng = np.random.default_rng(1)
    count, segments = 1000, 10
    angles = np.linspace(0.0, 2.0 * np.pi, 40, endpoint=False)
    loop = np.column_stack([0.1 * np.cos(angles), np.zeros(40), 0.3 + 0.1 * np.sin(angles)])
    chains = hook_chains(count, segments, rng)
    partner = hook_chains(1, segments, rng)[0] + np.array([0.05, 0.0, 0.02])
    weights = EntanglementWeights(alpha=1.0, beta=0.5, zeta=2.0, t_cap=0.25)
    repeats = 7 if quick else 21
    cases = [
        ("writhe_matrix_batch only", lambda: writhe_matrix_batch(chains, loop, closed_b=True)),
        ("score_candidates, loop", lambda: score_candidates(chains, loop, (), weights)),
        ("score_candidates, loop + partner", lambda: score_candidates(chains, loop, [partner], weights)),
    ]
    per_chain = median_seconds(
        lambda: [writhe_matrix(c, loop, closed_b=True) for c in chains], max(1, repeats // 3)
    )
    print(f"Batched scoring: K = {count} chains of {segments} segments vs a 40-segment loop")
    header = f"{'case':<34} {'median ms':>10} {'configs/s':>11} {'vs per-chain loop':>18}"
    print(header)
    print("-" * len(header))
    print(
        f"{'writhe_matrix per chain (loop)':<34} {per_chain * 1e3:10.2f} {count / per_chain:11.0f} {'1.00x':>18}"
    )
    for name, function in cases:
        seconds = median_seconds(function, repeats)
        print(f"{name:<34} {seconds * 1e3:10.2f} {count / seconds:11.0f} {per_chain / seconds:17.1f}x")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    arguments = parser.parse_args()
    load = ", ".join(f"{value:.2f}" for value in os.getloadavg())
    print(f"numpy {np.__version__}; load average {load} on {os.cpu_count()} cores (wall-clock medians)")
    print("goals: >= 1.5x topoly at N >= 256, >= 20000 configs/s\n")
    bench_gli(arguments.quick)
    bench_scoring(arguments.quick)


if __name__ == "__main__":
    main()
