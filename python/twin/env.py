"""``twin/PegInsert-v0``: the cell's force-guided peg-in-hole insertion as a Gymnasium
environment, over the library's step interface (``twin.Episode``, the Rust
``robot::insert::Episode``). docs/python.md documents the observation, the action, the
reward and the start error's distribution.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _twin

ENV_ID = "twin/PegInsert-v0"

# The flat observation's slices (see docs/python.md).
_FIELDS = {
    "force": slice(0, 3),
    "torque": slice(3, 6),
    "depth": slice(6, 7),
    "reported_pose": slice(7, 10),
    "command": slice(10, 14),
}


def register_envs() -> None:
    """Registers ``twin/PegInsert-v0`` with Gymnasium (done by ``import twin``)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="twin.env:PegInsertEnv")


class PegInsertEnv(gym.Env):
    """One force-guided insertion into the 0.1 mm-clearance hole, a control cycle a step.

    ``shape``: "circle", "square" or "radiused-square"; ``chamfer``: the chamfered hole;
    ``scene``: a ``twin.Scene`` or a scene path (the default cell when None);
    ``start_error``: a fixed (x mm, y mm, turn deg, tilt deg), else drawn per reset;
    ``max_steps``: truncation (140, the chapter's count); ``pace``: the motion step's
    multiple of the controller's; ``obs``: "flat" (a Box of 14), "dict" or "image" (the
    dict with a camera frame); ``image_size``: (width, height) of that frame;
    ``render_mode``: None or "rgb_array".
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 83}

    def __init__(
        self,
        shape: str = "square",
        chamfer: bool = False,
        scene: Union[None, str, "_twin.Scene"] = None,
        start_error: Optional[Tuple[float, float, float, float]] = None,
        max_steps: int = 140,
        pace: float = 2.0,
        obs: str = "flat",
        image_size: Tuple[int, int] = (160, 120),
        render_mode: Optional[str] = None,
    ) -> None:
        if obs not in ("flat", "dict", "image"):
            raise _twin.EnvError(f"obs {obs!r}: 'flat', 'dict' or 'image'")
        if render_mode not in (None, "rgb_array"):
            raise _twin.EnvError(f"render_mode {render_mode!r}: None or 'rgb_array'")
        if isinstance(scene, str):
            scene = _twin.Scene.load(scene)
        self._scene = scene
        self._kwargs: Dict[str, Any] = dict(
            shape=shape, chamfer=chamfer, scene=scene, start_error=start_error,
            max_steps=max_steps, pace=pace,
        )
        self._obs_kind = obs
        w, h = image_size
        if not (1 <= w <= 640 and 1 <= h <= 480 and 640 % w == 0 and 480 % h == 0
                and 640 // w == 480 // h):
            raise _twin.EnvError(
                f"image_size {image_size}: (640, 480) divided by a whole factor, e.g. (160, 120)"
            )
        self._image_size = (w, h)
        self.render_mode = render_mode
        # An episode to learn the action bounds from (its tare costs 8 control cycles).
        self._episode = _twin.Episode(seed=0, **self._kwargs)
        lat, ax, yaw = self._episode.bounds
        self.bounds = np.array([lat, lat, ax, yaw], dtype=np.float64)
        self.action_space = spaces.Box(-self.bounds, self.bounds, dtype=np.float64)
        box = lambda n: spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)  # noqa: E731
        if obs == "flat":
            self.observation_space = box(14)
        else:
            d = {k: box(s.stop - s.start) for k, s in _FIELDS.items()}
            if obs == "image":
                d["image"] = spaces.Box(0, 255, shape=(h, w), dtype=np.uint8)
            self.observation_space = spaces.Dict(d)
        self._frame: Optional[np.ndarray] = None
        self._seed = 0

    def _camera_frame(self) -> np.ndarray:
        """Zone 2 as the camera saw it for this episode's seed, downscaled by block means."""
        if self._frame is None:
            scene = self._scene if self._scene is not None else _twin.Scene.load()
            frame, _ = _twin.render(scene, 2, self._seed)
            w, h = self._image_size
            k = 640 // w
            small = frame.reshape(h, k, w, k).mean(axis=(1, 3))
            self._frame = np.ascontiguousarray(np.round(small).astype(np.uint8))
        return self._frame

    def _observation(self, flat: np.ndarray) -> Any:
        if self._obs_kind == "flat":
            return flat
        d = {k: flat[s].copy() for k, s in _FIELDS.items()}
        if self._obs_kind == "image":
            d["image"] = self._camera_frame()
        return d

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Any, Dict[str, Any]]:
        super().reset(seed=seed)
        kwargs = dict(self._kwargs)
        if options and "start_error" in options:
            kwargs["start_error"] = options["start_error"]
        self._seed = int(self.np_random.integers(0, 2**63 - 1))
        self._episode = _twin.Episode(seed=self._seed, **kwargs)
        self._frame = None
        info = {"start_error": self._episode.start_error, "episode_seed": self._seed}
        return self._observation(self._episode.observation()), info

    def step(self, action: Any) -> Tuple[Any, float, bool, bool, Dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        obs, reward, terminated, truncated, info = self._episode.step(a)
        return self._observation(obs), float(reward), bool(terminated), bool(truncated), info

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode != "rgb_array":
            return None
        g = self._camera_frame()
        return np.repeat(g[:, :, None], 3, axis=2)

    def scripted_action(self) -> np.ndarray:
        """The twin's own controller's decision now (zeros once it gave up): the baseline."""
        a = self._episode.scripted_action()
        return np.zeros(4) if a is None else np.clip(a, -self.bounds, self.bounds)


def scripted_policy(env: gym.Env) -> Callable[[Any], np.ndarray]:
    """The scripted baseline: the twin's force-guided controller behind the step interface."""
    inner = env.unwrapped
    return lambda _obs: inner.scripted_action()


def random_policy(env: gym.Env, seed: int = 0) -> Callable[[Any], np.ndarray]:
    """Uniform random actions in the action space, seeded."""
    env.action_space.seed(seed)
    return lambda _obs: env.action_space.sample()


def evaluate(
    make_policy: Callable[[gym.Env], Callable[[Any], np.ndarray]],
    seeds: Iterable[int],
    **env_kwargs: Any,
) -> Dict[str, float]:
    """Runs one episode per seed; gives the success rate, the mean steps, and the mean and
    largest peak contact force (N) over the episodes."""
    env = PegInsertEnv(**env_kwargs)
    policy = make_policy(env)
    successes, steps, peaks = 0, [], []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        successes += bool(info["success"])
        steps.append(info["steps"])
        peaks.append(info["peak_force_n"])
    n = max(len(steps), 1)
    return {
        "episodes": len(steps),
        "success_rate": successes / n,
        "mean_steps": float(np.mean(steps)) if steps else 0.0,
        "mean_peak_force_n": float(np.mean(peaks)) if peaks else 0.0,
        "max_peak_force_n": float(np.max(peaks)) if peaks else 0.0,
    }


class PegInsertBatch:
    """``n`` environments stepped together on ``threads`` threads (``twin.step_many``),
    each resetting itself when its episode ends (its last observation and info are in
    ``info["final_observation"]``, ``info["final_info"]``)."""

    def __init__(self, n: int, threads: int = 2, seed: int = 0, **env_kwargs: Any) -> None:
        self.envs: List[PegInsertEnv] = [PegInsertEnv(**env_kwargs) for _ in range(n)]
        self.threads = threads
        self._seed = seed

    def reset(self) -> np.ndarray:
        obs = [e.reset(seed=self._seed + i)[0] for i, e in enumerate(self.envs)]
        return np.stack(obs)

    def step(
        self, actions: np.ndarray
    ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, List[Dict[str, Any]]]:
        eps = [e._episode for e in self.envs]
        out = _twin.step_many(eps, np.asarray(actions, dtype=np.float64), self.threads)
        obs, rew, term, trunc, infos = [], [], [], [], []
        for e, (o, r, te, tr, info) in zip(self.envs, out):
            if te or tr:
                info = {"final_observation": o, "final_info": info}
                o, _ = e.reset()
            obs.append(o)
            rew.append(r)
            term.append(te)
            trunc.append(tr)
            infos.append(info)
        return np.stack(obs), np.array(rew), np.array(term), np.array(trunc), infos
