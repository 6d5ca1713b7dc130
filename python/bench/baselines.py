"""The random policy and the scripted baseline over 100 seeds: success rate, mean steps,
peak force, for each hole.

    target/pyvenv/bin/python python/bench/baselines.py
"""

import sys

from twin import env as tenv


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    for shape in ("square", "circle", "radiused-square"):
        for chamfer in (False, True):
            for name, policy in (
                ("scripted", tenv.scripted_policy),
                ("random", lambda e: tenv.random_policy(e, 0)),
            ):
                f = tenv.evaluate(policy, range(n), shape=shape, chamfer=chamfer)
                print(
                    f"{shape:>15} {'chamfered' if chamfer else 'chamferless':>11} {name:>8}: "
                    f"success {100 * f['success_rate']:5.1f}%, mean steps {f['mean_steps']:6.1f}, "
                    f"peak force mean {f['mean_peak_force_n']:6.2f} N, max {f['max_peak_force_n']:6.2f} N",
                    flush=True,
                )


if __name__ == "__main__":
    main()
