"""Speed of the bindings: env steps per second without and with a 160x120 image, and
twin.render through Python against the same library call timed in Rust.

    target/pyvenv/bin/python python/bench/speed.py   # after a release build of the extension

Targets: >= 1000 steps/s without images, >= 100 with a 160x120 image, twin.render within
10% of the Rust call. One core: the env runs on the calling thread.
"""

import time

import numpy as np

import twin
from twin.env import PegInsertEnv


def steps_per_second(env, steps, seed=0):
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    actions = rng.uniform(-env.bounds, env.bounds, size=(steps, 4))
    resets = 0
    started = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset(seed=seed + resets + 1)
            resets += 1
    return steps / (time.perf_counter() - started), resets


def main():
    flat = PegInsertEnv(shape="square", chamfer=False)
    rate, resets = steps_per_second(flat, 3000)
    print(f"env steps/s, no image: {rate:.0f} (3000 random steps, {resets} resets in them)")
    image = PegInsertEnv(shape="square", chamfer=False, obs="image", image_size=(160, 120))
    rate, resets = steps_per_second(image, 1500)
    print(f"env steps/s, 160x120 image: {rate:.0f} (1500 random steps, {resets} resets in them)")
    env = PegInsertEnv()
    env.reset(seed=1)
    started = time.perf_counter()
    for _ in range(200):
        env._episode.observation()
    print(f"reset alone: ", end="")
    started = time.perf_counter()
    for s in range(20):
        env.reset(seed=s)
    print(f"{1e3 * (time.perf_counter() - started) / 20:.1f} ms")

    scene = twin.Scene.load()
    n = 20
    twin.render(scene, 1, 1)  # the renderer's device, made once
    rust_s = twin._twin.render_seconds_in_rust(scene, 1, 1, n)
    started = time.perf_counter()
    for _ in range(n):
        twin.render(scene, 1, 1)
    py_s = (time.perf_counter() - started) / n
    rust_s2 = twin._twin.render_seconds_in_rust(scene, 1, 1, n)
    rust = min(rust_s, rust_s2)
    print(
        f"render zone 1: Rust {1e3 * rust:.2f} ms, Python {1e3 * py_s:.2f} ms a frame "
        f"({100 * (py_s / rust - 1):+.1f}%)"
    )


if __name__ == "__main__":
    main()
