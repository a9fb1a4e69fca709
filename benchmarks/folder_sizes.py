"""Sizes of a run folder, file by file: the bundled 30 s run and the same run for 100 s.

    python benchmarks/folder_sizes.py [--durations 30 100] [--log-choices]

Each run is ``fuzzy-sm run scenarios/cartpole_hfsmc.yaml --out <temporary folder>``
(video included) as a user runs it; the 100 s run is the same scenario file with
only ``simulation.duration`` changed. The table printed is what docs/outputs.md, "The trajectory's rate, and the folder's size",
shows.

With ``--log-choices``, the 30 s run's log is also written in the ways a plain
``.npz`` (one ``numpy.load`` reads) allows: zip's deflate at levels 1, 6 and 9,
bzip2 and LZMA, each array row-major (C order) or column-major (Fortran order).
Every variant is read back and compared bit for bit with the log; the size and
the time to write it are printed, then each array's size in the run's own log.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np
import yaml

from fuzzy_sm.log import GROUPS

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "cartpole_hfsmc.yaml"


def run_folder(duration: float, folder: Path) -> Path:
    """``fuzzy-sm run`` of the bundled scenario lasting ``duration`` seconds, into ``folder``."""
    scenario, text = SCENARIO, SCENARIO.read_text()
    if duration != yaml.safe_load(text)["simulation"]["duration"]:
        changed = re.sub(r"(?m)^(  duration: )\S+", rf"\g<1>{duration:g}", text, count=1)  # comments kept
        assert yaml.safe_load(changed)["simulation"]["duration"] == duration
        scenario = folder / f"cartpole_hfsmc_{duration:g}s.yaml"
        scenario.write_text(changed)
    out = folder / f"{duration:g}s"
    done = subprocess.run([sys.executable, "-m", "fuzzy_sm", "run", str(scenario), "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        sys.exit(f"fuzzy-sm run ({duration:g} s) failed: {done.stderr.strip()}")
    return out


def size_text(n: int) -> str:
    return f"{n / 1e6:.2f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


def size_table(folders: dict[float, Path]) -> str:
    names = sorted({p.name for out in folders.values() for p in out.iterdir()})
    header = "| file | " + " | ".join(f"{d:g} s run" for d in folders) + " |"
    lines = [header, "|---" * (len(folders) + 1) + "|"]
    for name in names:
        cells = [size_text((out / name).stat().st_size) if (out / name).exists() else "-" for out in folders.values()]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    totals = [size_text(sum(p.stat().st_size for p in out.iterdir())) for out in folders.values()]
    lines.append("| **the folder** | " + " | ".join(f"**{t}**" for t in totals) + " |")
    return "\n".join(lines)


def write_npz(arrays: dict[str, np.ndarray], path: Path, compression: int, level: int | None, order: str) -> None:
    with zipfile.ZipFile(path, "w", compression=compression, compresslevel=level, allowZip64=True) as archive:
        for name, values in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asfortranarray(values) if order == "F" else values)


def log_choices(log_path: Path) -> str:
    """Size and write time of the log under each plain-npz choice, each checked bit for bit."""
    with np.load(log_path) as data:
        arrays = {name: data[name] for name in data.files}
    raw = sum(a.nbytes for a in arrays.values())
    lines = [f"the log's arrays: {size_text(raw)} uncompressed", "",
             "| compression | order | log.npz | write time |", "|---|---|---|---|"]
    choices = [("deflate, level 1", zipfile.ZIP_DEFLATED, 1), ("deflate, level 6", zipfile.ZIP_DEFLATED, 6),
               ("deflate, level 9", zipfile.ZIP_DEFLATED, 9), ("bzip2", zipfile.ZIP_BZIP2, 9),
               ("LZMA", zipfile.ZIP_LZMA, None)]
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "log.npz"
        for label, compression, level in choices:
            for order in ("C", "F"):
                started = time.perf_counter()
                write_npz(arrays, path, compression, level, order)
                elapsed = time.perf_counter() - started
                with np.load(path) as back:
                    assert all(np.array_equal(back[k], v) and back[k].dtype == v.dtype for k, v in arrays.items())
                lines.append(f"| {label} | {order} | {size_text(path.stat().st_size)} | {elapsed:.2f} s |")
    lines += ["", "| member of the run's log.npz | raw | deflated |", "|---|---|---|"]
    with zipfile.ZipFile(log_path) as archive:
        for info in archive.infolist():
            if info.filename.removesuffix(".npy") in GROUPS:
                lines.append(f"| `{info.filename}` | {size_text(info.file_size)} | {size_text(info.compress_size)} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[30.0, 100.0])
    parser.add_argument("--log-choices", action="store_true", help="also compare the ways log.npz could be written")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        folders = {d: run_folder(d, Path(scratch)) for d in args.durations}
        print(size_table(folders))
        if args.log_choices:
            print()
            print(log_choices(folders[args.durations[0]] / "log.npz"))


if __name__ == "__main__":
    main()
