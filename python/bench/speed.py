"""Speed of the bindings: env steps per second without and with a 160x120 image, and
twin.render through Python against the same library call timed in Rust.

    target/pyvenv/bin/python python/bench/speed.py   # after a release build of the extension

Targets: >= 1000 steps/s without images, >= 100 with a 160x120 image, twin.render within
10% of the Rust call. One core: the env runs on the calling thread.
"""

import time

import numpy as np

import twin
from twin.env import PegInsertEnv, scripted_policy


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
    env = PegInsertEnv(shape="square", chamfer=True)
    policy = scripted_policy(env)
    steps, started = 0, time.perf_counter()
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, term, trunc, _ = env.step(policy(obs))
            steps += 1
            if term or trunc:
                break
    rate = steps / (time.perf_counter() - started)
    print(f"env steps/s, scripted into the chamfered hole (in contact): {rate:.0f} ({steps} steps, 10 resets)")
    started = time.perf_counter()
    for s in range(20):
        env.reset(seed=s)
    print(f"reset alone: {1e3 * (time.perf_counter() - started) / 20:.1f} ms")

    scene = twin.Scene.load()
    twin.render(scene, 1, 1)  # the renderer's device, made once
    # Alternating rounds, the best of each side: the machine's other load moves both.
    rust, py = [], []
    for _ in range(5):
        rust.append(twin._twin.render_seconds_in_rust(scene, 1, 1, 4))
        started = time.perf_counter()
        for _ in range(4):
            twin.render(scene, 1, 1)
        py.append((time.perf_counter() - started) / 4)
    r, p = min(rust), min(py)
    print(
        f"render zone 1 (settling included): Rust {1e3 * r:.2f} ms, Python {1e3 * p:.2f} ms "
        f"a frame ({100 * (p / r - 1):+.1f}%)"
    )


if __name__ == "__main__":
    main()
