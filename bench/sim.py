"""Benchmark of bt.sim: physics steps per second per scene and camera milliseconds per frame.

Baselines measured in the same run:
    * physics: bare ``p.stepSimulation`` on the same world (no base motion, sphere motion or criteria);
    * cameras: bare ``p.getCameraImage`` with the same matrices (no depth conversion, segmentation
      decoding or noise).

Usage: ``python bench/sim.py [--steps 1200] [--frames 20] [--repeats 3]``. Figures are noisy on a shared machine.
"""

from __future__ import annotations

import argparse
import functools
import time

import numpy as np
import pybullet as p

from bt.sim import World
from bt.sim.camera import Camera
from bt.sim.scenes import REFERENCE_HOOK_LEFT_ARM


def _setup_carry(world: World, walking: bool) -> None:
    robots = [world.add_robot("left", {"model": "nao"}), world.add_robot("right", {"model": "nao"})]
    world.ready()
    if not walking:
        return
    hook = list(REFERENCE_HOOK_LEFT_ARM.values())
    for robot, pose in zip(robots, world.scene.reference_grasp_poses(), strict=True):
        robot.set_posture("crouch", 0.0)
        robot.reset_base_pose(*pose)
        robot.reset_joint_positions(dict(zip(robot.arm_joints("left"), hook, strict=True)))
    world.step(120)
    for robot in robots:
        robot.set_posture("stand", 1.0)
    world.step(300)
    heading = world.scene.reference_grasp_poses()[0][2]
    for robot in robots:
        robot.set_base_velocity(0.2 * np.cos(heading), 0.2 * np.sin(heading), 0.0)


CASES = [
    ("empty", "1 panda", lambda w: (w.add_robot("arm", {"model": "panda", "base": [0, 0, 0, 0]}), w.ready())),
    (
        "empty",
        "1 nao walking",
        lambda w: (w.add_robot("a", {"model": "nao"}).set_base_velocity(0.2, 0, 0), w.ready()),
    ),
    (
        "pick_and_place",
        "1 panda",
        lambda w: (w.add_robot("arm", {"model": "panda", "base": [0, 0, 0, 0]}), w.ready()),
    ),
    ("basket_carry", "2 nao idle", lambda w: _setup_carry(w, walking=False)),
    ("basket_carry", "2 nao carrying", lambda w: _setup_carry(w, walking=True)),
]


def bench_physics(steps: int, repeats: int) -> list[tuple]:
    rows = []
    for scene, robots, setup in CASES:
        with World(scene=scene, seed=0) as world:
            setup(world)
            ours = bare = 0.0
            for _ in range(repeats):  # alternate and keep the best of each: less noise on a shared machine
                start = time.perf_counter()
                world.step(steps)
                ours = max(ours, steps / (time.perf_counter() - start))
                start = time.perf_counter()
                for _ in range(steps):
                    p.stepSimulation(physicsClientId=world.client)
                bare = max(bare, steps / (time.perf_counter() - start))
            rows.append((scene, robots, ours, bare, ours / bare, ours / world.physics_hz))
    return rows


def _per_call_ms(function, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        function()
    return (time.perf_counter() - start) / calls * 1000.0


def bench_cameras(frames: int, repeats: int) -> list[tuple]:
    rows = []
    for renderer in ("tiny", "egl"):
        try:
            world = World(scene="pick_and_place", seed=0, renderer=renderer)
        except RuntimeError as error:
            print(f"skipping {renderer}: {error}")
            continue
        with world:
            world.add_robot("arm", {"model": "panda", "base": [0, 0, 0, 0]})
            world.ready()
            for width, height in ((160, 120), (320, 240)):
                camera = Camera(
                    world,
                    width=width,
                    height=height,
                    vertical_fov_deg=55.0,
                    near=0.1,
                    far=4.0,
                    eye=(1.6, 0.05, 1.15),
                    target=(0.45, 0.05, 0.2),
                    depth_noise_std=0.001,
                )
                frame = camera.capture()  # warm-up
                view = frame.view_matrix.flatten(order="F").tolist()
                projection = frame.projection_matrix.flatten(order="F").tolist()
                flag = p.ER_TINY_RENDERER if renderer == "tiny" else p.ER_BULLET_HARDWARE_OPENGL

                bare_capture = functools.partial(
                    p.getCameraImage,
                    width,
                    height,
                    view,
                    projection,
                    renderer=flag,
                    flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                    physicsClientId=world.client,
                )
                ours = bare = cloud = float("inf")
                for _ in range(repeats):  # alternate, keep the fastest of each
                    ours = min(ours, _per_call_ms(camera.capture, frames))
                    bare = min(bare, _per_call_ms(bare_capture, frames))
                    cloud = min(cloud, _per_call_ms(frame.deproject, frames))
                rows.append((renderer, f"{width}x{height}", ours, bare, ours / bare, cloud))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1200, help="physics steps per scene")
    parser.add_argument("--frames", type=int, default=20, help="frames per camera case")
    parser.add_argument("--repeats", type=int, default=3, help="alternating repetitions (best kept)")
    args = parser.parse_args()
    physics = bench_physics(args.steps, args.repeats)
    cameras = bench_cameras(args.frames, args.repeats)
    print(
        f"\nPhysics at 240 Hz, best of {args.repeats} x {args.steps} steps "
        "(baseline: bare p.stepSimulation on the same world, no base/sphere motion or criteria)"
    )
    print(
        f"| {'scene':<15} | {'robots':<15} | {'bt.sim steps/s':>14} | {'bare steps/s':>12} | {'ratio':>5} | {'x real time':>11} |"
    )
    print(f"|{'-' * 17}|{'-' * 17}|{'-' * 16}|{'-' * 14}|{'-' * 7}|{'-' * 13}|")
    for scene, robots, ours, bare, ratio, realtime in physics:
        print(
            f"| {scene:<15} | {robots:<15} | {ours:>14.0f} | {bare:>12.0f} | {ratio:>5.2f} | {realtime:>11.1f} |"
        )
    print(
        f"\nCamera RGB + depth + segmentation, pick_and_place scene, best of {args.repeats} x {args.frames} frames "
        "(baseline: bare p.getCameraImage)"
    )
    print(
        f"| {'renderer':<8} | {'size':<7} | {'Camera.capture ms':>17} | {'bare ms':>7} | {'ratio':>5} | {'deproject all ms':>16} |"
    )
    print(f"|{'-' * 10}|{'-' * 9}|{'-' * 19}|{'-' * 9}|{'-' * 7}|{'-' * 18}|")
    for renderer, size, ours, bare, ratio, cloud in cameras:
        print(
            f"| {renderer:<8} | {size:<7} | {ours:>17.1f} | {bare:>7.1f} | {ratio:>5.2f} | {cloud:>16.1f} |"
        )


if __name__ == "__main__":
    main()
