"""Renders the start of each of the eight stages of Assembly-v0 (seed 0) into one image for the README.

Usage: ``python scripts/render_stages.py docs/stages.png``
"""

import sys

import gymnasium as gym
import imageio.v3 as iio
import numpy as np

import srl_gym  # noqa: F401 (registers the ids)
from srl_gym.demo import CAMERA, STAGES

out = sys.argv[1] if len(sys.argv) > 1 else "docs/stages.png"
env = gym.make("srl_gym/Assembly-v0", render_mode="rgb_array", width=320, height=320, camera=CAMERA)
tiles = []
for k in range(1, 9):
    env.reset(seed=0, options={"stage": k})
    tiles.append(env.render())
rows = [np.concatenate(tiles[i : i + 4], axis=1) for i in (0, 4)]
iio.imwrite(out, np.concatenate(rows, axis=0))
print(f"wrote {out} (stages: {', '.join(STAGES)})")
