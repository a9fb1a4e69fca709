"""Frames of paper 004's continuum robot under FBSA-VSC and the noise load, side by side.

Writes the README's picture (docs/images/paper004_continuum.png)::

    .venv/bin/python docs/examples/continuum_frames.py docs/images/paper004_continuum.png

Simulates ``continuum_fbsa_vsc`` in memory (its noise level first runs
``continuum_vsc_noiseless``: about a minute in all), renders the run at 10 frames
per second and keeps the frames at t = 0, 0.1, 0.2 and 3 s, each module drawn as a
segment whose two sides stretch as it bends (docs/models/continuum3.md).
"""

import sys
from pathlib import Path

import matplotlib.image
import numpy as np

import fuzzy_sm

TIMES = (0.0, 0.1, 0.2, 3.0)
FPS = 10


def main(out: Path) -> None:
    run = fuzzy_sm.simulate("continuum_fbsa_vsc")
    frames = run.video(fps=FPS, width=320, height=480, quality="fine")  # the picture committed in docs/images
    picked = [frames[min(round(t * FPS), len(frames) - 1)] for t in TIMES]
    strip = np.concatenate([np.pad(f, ((0, 0), (2, 2), (0, 0)), constant_values=255) for f in picked], axis=1)
    matplotlib.image.imsave(out, strip)
    print(f"{out}: frames at t = {', '.join(f'{t:g}' for t in TIMES)} s of {run.status} run continuum_fbsa_vsc")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("continuum_frames.png"))
