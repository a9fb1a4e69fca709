"""One frame of the default video at each picture quality: what ``fast`` trades against ``fine``.

Writes the pictures of docs/performance.md, "The default video"::

    .venv/bin/python docs/examples/video_quality_frames.py docs/images

Simulates ``cartpole_hfsmc`` in memory and draws the frame at ``TIME`` s of its video
(640x360, camera ``side``, as the scenario has it) twice: ``video_before.png`` at quality
``fine`` (4x multisampling, the first release's picture) and ``video_after.png`` at
``fast`` (no multisampling, the default).
"""

import sys
from pathlib import Path

import matplotlib.image

import fuzzy_sm
from fuzzy_sm.render import render_frames

TIME, FPS = 0.2, 30


def main(folder: Path) -> None:
    run = fuzzy_sm.simulate("cartpole_hfsmc")
    keep = run.t <= TIME + 1e-9  # only the frames up to TIME are drawn
    video = run.setup.scenario.config.outputs.video
    for name, quality in (("video_before.png", "fine"), ("video_after.png", "fast")):
        frames = render_frames(run.setup.model, run.t[keep], run.qpos[keep], fps=FPS, width=video.width,
                               height=video.height, camera=run.setup.camera, workers=1, quality=quality)
        matplotlib.image.imsave(folder / name, frames[-1])
        print(folder / name)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "."))
