"""Change one parameter of a bundled scenario and see what it does to the run.

    python docs/examples/change_a_parameter.py [FOLDER]

Paper 001's cart-pole HFSMC as bundled, and the same with a pole four times heavier,
each simulated for 3 s in memory; prints a metric of each, saves a plot comparing
them into FOLDER (default: a new temporary folder) and renders a short video of the
heavier run (written into FOLDER when one is given).
"""

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a script: write the figure, never open a window
import matplotlib.pyplot as plt  # noqa: E402

import fuzzy_sm  # noqa: E402

given = Path(sys.argv[1]) if len(sys.argv) > 1 else None
folder = given or Path(tempfile.mkdtemp(prefix="fuzzy_sm_example_"))
folder.mkdir(parents=True, exist_ok=True)

bundled = fuzzy_sm.load("cartpole_hfsmc").replace({"simulation.duration": 3})
heavier = bundled.replace({"plant.pole_mass": 0.2})  # the bundled pole is 0.05 kg (models/cartpole.xml)
runs = {"pole 0.05 kg": fuzzy_sm.simulate(bundled), "pole 0.2 kg": fuzzy_sm.simulate(heavier)}

for label, run in runs.items():
    control = run.metrics["control"]
    print(f"{label}: {run.status}, control effort ISV = {control['isv']:.6g}, max |u| = {control['max_abs']:.4g} N")

figure, (angle, force) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
for label, run in runs.items():
    angle.plot(run.t, run["x1"], label=label)
    force.plot(run.t, run["u"], label=label)
angle.set_ylabel("pole angle x1 [rad]")
force.set_ylabel("force u [N]")
force.set_xlabel("t [s]")
angle.legend()
figure.savefig(folder / "pole_mass.png", dpi=100)
print(f"plot: {folder / 'pole_mass.png'}")

frames = runs["pole 0.2 kg"].video(fps=15, width=320, height=180)  # uint8 (frames, height, width, 3)
print(f"video: {frames.shape[0]} frames of {frames.shape[2]}x{frames.shape[1]} (mediapy.show_video(frames, fps=15))")
if given:
    print(f"video: {runs['pole 0.2 kg'].save_video(folder / 'pole_0.2kg.mp4', fps=15, width=320, height=180)}")
