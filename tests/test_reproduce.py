"""`fuzzy-sm reproduce` and `fuzzy-sm compare`: regenerated reports, reused runs, the tiled video."""

import re
import shutil

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, cli

from fuzzy_sm.compare import compare
from fuzzy_sm.reproduce import ClaimResult, Ordering, bundled_papers, run_paper, verdict, write_report
from fuzzy_sm.scenario import ScenarioError, build, load_scenario

NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def numbers_and_text(markdown: str):
    return [float(n) for n in NUMBER.findall(markdown)], NUMBER.sub("#", markdown)


def with_committed_ladders(docs, root):
    """``docs`` holding the committed ladders' and tunes' results, which a page's "Survives a bench" and
    "Tuned on equal budget" sections read."""
    for name in ("ladder.json", "tuned.json"):
        for found in (root / "docs" / "reproduction").glob(f"[0-9][0-9][0-9]/{name}"):
            (docs / found.parent.name).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(found, docs / found.parent.name / name)
    return docs


def assert_same_report(fresh: str, committed: str):
    fresh_numbers, fresh_text = numbers_and_text(fresh)
    committed_numbers, committed_text = numbers_and_text(committed)
    assert fresh_text == committed_text
    np.testing.assert_allclose(fresh_numbers, committed_numbers, rtol=1e-6, atol=1e-12)


@pytest.mark.slow  # 9 s: a whole report regenerated
def test_a_regenerated_report_equals_the_committed_one(tmp_path, root):
    papers = bundled_papers(SCENARIOS)
    report = run_paper("001", papers["001"], tmp_path / "runs", fresh=True)
    path = write_report(report, with_committed_ladders(tmp_path / "docs", root))
    assert_same_report(path.read_text(), (root / "docs" / "reproduction" / "001.md").read_text())
    assert (tmp_path / "docs" / "001" / "comparison.png").stat().st_size > 0


@pytest.mark.slow  # every paper: about two minutes with two processes
def test_the_committed_reproduction_is_what_the_command_writes(tmp_path, root):
    docs = with_committed_ladders(tmp_path / "docs", root)
    done = cli("reproduce", "--paper", "all", "--jobs", "2", "--docs", docs, "--runs", tmp_path / "runs")
    assert done.returncode == 0, done.stderr
    committed = root / "docs" / "reproduction"
    for name in ["README.md"] + [f"{p}.md" for p in bundled_papers(SCENARIOS)]:
        assert_same_report((tmp_path / "docs" / name).read_text(), (committed / name).read_text())


def claim(scenario, reproduced, kind="value", label="x"):
    return ClaimResult(scenario, label, "Table 1", "m", "1", 1.0, 1.0, 1.0, reproduced, kind, "")


def ordering(holds, label="x"):
    return Ordering("m", label, "a", "b", (1.0, 2.0), (1.0, 2.0 if holds else 0.5), holds)


def test_verdict_rules():
    assert verdict([claim("a", True)], [ordering(True)], [])[0] == "reproduced"
    assert verdict([claim("a", False)], [ordering(True)], [])[0] == "ordering only"
    headline, detail, _ = verdict([claim("a", False)], [ordering(True), ordering(False, "ISV")], [])
    assert headline == "not reproduced" and "reversed: ISV" in detail
    headline, detail, corrected = verdict([claim("printed", False, "equals"), claim("a", True)], [], ["printed"])
    assert headline == "the paper's design fails in physics" and corrected == "reproduced"


def test_paper_blocks_are_validated(tmp_path):
    data = yaml.safe_load((SCENARIOS / "arm_vsc.yaml").read_text())
    data["paper"]["claims"][0]["at_most"] = 3
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"paper.claims\[0\]: a claim needs exactly one of value, at_most"):
        load_scenario(path)
    data = yaml.safe_load((SCENARIOS / "arm_smc.yaml").read_text())
    data["expect"][0]["metric"] = "outputs.x9.iae"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"expect\[0\].metric: expected outputs.<x1\|x2>"):
        build(load_scenario(path))


def test_unknown_paper_is_bad_input():
    done = cli("reproduce", "--paper", "999")
    assert done.returncode == 2 and "no bundled scenario reproduces paper '999'" in done.stderr


def short(tmp_path, name, **changes):
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data["simulation"]["duration"] = changes.pop("duration", 2.0)
    data.pop("expect", None)
    data.update(changes)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.slow  # 5 s: two comparisons
def test_compare_reuses_finished_runs_and_reruns_changed_ones(tmp_path):
    first = [short(tmp_path, "cartpole_hfsmc"), short(tmp_path, "cartpole_lqr")]
    events = []
    compare([load_scenario(p) for p in first], tmp_path / "out", on_run=lambda *a: events.append(a))
    assert [e[3] for e in events] == [False, False]
    events.clear()
    compare([load_scenario(p) for p in first], tmp_path / "out", on_run=lambda *a: events.append(a))
    assert [e[3] for e in events] == [True, True]  # reused: same text, seed and code
    short(tmp_path, "cartpole_lqr", duration=1.5)  # the file changes
    events.clear()
    result = compare([load_scenario(p) for p in first], tmp_path / "out", on_run=lambda *a: events.append(a))
    assert [e[3] for e in events] == [True, False]
    assert len(result.results[1].log) == 1500
    events.clear()
    compare([load_scenario(p) for p in first], tmp_path / "out", fresh=True, on_run=lambda *a: events.append(a))
    assert [e[3] for e in events] == [False, False]


@pytest.mark.slow  # renders and reads back a tiled video: the slow suite keeps the default one under 3 min
def test_compare_tiles_a_converging_and_a_diverging_run_on_one_clock(tmp_path):
    import imageio_ffmpeg
    import mediapy

    paths = [short(tmp_path, "cartpole_hfsmc"), short(tmp_path, "cartpole_hfsmc_printed")]
    comparison = compare([load_scenario(p) for p in paths], tmp_path / "out", video=True)
    assert {r.status for r in comparison.results} == {"ok", "diverged"}
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    video = mediapy.read_video(str(comparison.files["video"]))
    assert abs(len(video) - 60) <= 2 and video.shape[2] == 2 * 480  # two tiles side by side
    def red(frame):
        frame = frame[:, 480:].astype(int)  # the diverged tile
        return ((frame[..., 0] > 200) & (frame[..., 1] < 120) & (frame[..., 2] < 120)).sum()

    assert red(video[-1]) > red(video[5]) + 60  # after its end, the tile says DIVERGED in red
    for name in ("comparison.md", "comparison.csv", "comparison.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0
    shutil.rmtree(tmp_path / "out")


def test_the_summary_page_names_the_command_and_counts_the_claims_as_the_console(tmp_path):
    """After ``reproduce --paper 001`` the summary says so, and counts the claims the verdict counts (the diverged
    as-printed design's apart), as the console's "with the corrections: ... (4 of 4 claims)" does. No run: a report
    made by hand."""
    from fuzzy_sm.reproduce import PaperReport, write_summary

    plot = tmp_path / "comparison.png"
    plot.write_bytes(b"png")
    claims = [claim("fixed", True), claim("fixed", True, label="y"), claim("printed", False, label="z")]
    headline, detail, corrected = verdict(claims, [], ["printed"])
    report = PaperReport("001", "A title", "A. Author, Venue 2014", ["fixed", "printed"],
                         {"fixed": "proposed", "printed": "proposed, as printed"}, claims, [], headline, detail,
                         corrected, {"fixed": "ok", "printed": "diverged"}, plot=str(plot))
    report.failed_as_printed = ["printed"]
    write_report(report, tmp_path / "docs")
    assert "(2 of 2 claims within tolerance)" in detail  # what the console prints
    page = write_summary(tmp_path / "docs", "fuzzy-sm reproduce --paper 001").read_text()
    assert "Written by `fuzzy-sm reproduce --paper 001` (the other papers' rows" in page
    assert "Written by `fuzzy-sm reproduce --paper all`" not in page
    assert "| 2 of 2 (as printed: 0 of 1) |" in page
    assert "Written by `fuzzy-sm reproduce --paper all`;" in write_summary(tmp_path / "docs").read_text()


def test_a_paper_block_cites_the_paper_and_an_old_seed_file_still_loads(tmp_path, root):
    """``paper.seed_file`` named a file never shipped: no bundled scenario or page names one now, and an older
    scenario that still has it loads (the field is deprecated and ignored)."""
    text = (SCENARIOS / "cartpole_hfsmc.yaml").read_text()
    assert "seed_file" not in text and "\npaper:\n" in text
    old = tmp_path / "old.yaml"
    old.write_text(text.replace("\npaper:\n", "\npaper:\n  seed_file: 001_0123456789abcdef.txt\n", 1))
    assert load_scenario(old).config.paper.citation == load_scenario(SCENARIOS / "cartpole_hfsmc.yaml").config.paper.citation
    for path in [*SCENARIOS.glob("*.yaml"), *(root / "docs").rglob("*.md")]:
        assert "seed_file" not in path.read_text() and "seed text" not in path.read_text(), path
