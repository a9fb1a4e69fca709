"""Every documentation reference lands inside the repository (issue 14).

* No file points a reader at material outside the repository (the internal
  reference folders next to it).
* Every ``docs/<path>.md`` cited in the package, the scenarios, the models, the
  sweeps, the tests, the benchmarks, the README or the docs exists, and every
  Markdown link between pages resolves.
* Every section ``§N`` cited names a numbered heading (``## N.``, ``### N.M``) of its
  page: the page cited just before it in the same clause, else (in a docs page) that
  page itself, else (elsewhere) the last page the file cited. A ``§N`` that belongs
  to no page — an orphan of a document users do not have — fails, except a paper's own
  section (``paper 002 §4``).
* Nothing cites the specification those pages replace (``spec §3.7``, ``spec cartpole.md``).
* A heading named in quotes right after a page (``docs/controllers/x.md "Adaptive laws"``)
  is a heading of that page.

The controller pages (``docs/controllers/``) and the files that cite them are
written on another branch; until that directory exists those files are left out of
the section checks and citations of its pages are not required to resolve.
"""

import functools
import posixpath
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ["fuzzy_sm", "scenarios", "models", "sweeps", "tests", "benchmarks", "docs", "README.md", "CHANGELOG.md"]
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".xml", ".toml", ".txt", ".json", ".csv", ".cfg", ".ini"}
THIS = Path(__file__).resolve()
CONTROLLER_PAGES = ROOT / "docs" / "controllers"
# Citing the controller pages: their code and tests (the other branch replaces their citations).
CONTROLLER_FILES = ("fuzzy_sm/control/", "fuzzy_sm/fuzzy/", "tests/test_hierarchical.py", "tests/test_terminal.py",
                    "tests/test_arm_controllers.py", "tests/test_paper00")

OUTSIDE = re.compile("(?:" + "shared" + "|" + "seeds" + ")/")  # spelled apart so that this file does not match itself
PAGE = re.compile(r"(?<![\w/.-])(?:\.\./)*[\w-]+(?:/[\w-]+)*\.md")
# Pages code may cite by their file name alone (``hierarchical_smc.md §5``): the written ones, not the generated.
CITABLE = ("docs/models/", "docs/controllers/", "docs/metrics.md", "docs/reliability.md")
CONTROLLER_NAMES = ("hierarchical_smc.md", "arm_smc.md", "decoupled_smc.md", "vsc.md", "linear.md", "fuzzy_systems.md")
SECTION = re.compile(r"§\s?(\d+(?:\.\d+)*)")
QUOTED = re.compile(r"""^`?,?[ \n]?["'“]([^"'”\n]{3,80})["'”]""")
HEADING = re.compile(r"^#{1,6}\s+(\d+(?:\.\d+)*)?\.?\s*(.*)$", re.MULTILINE)
LINK = re.compile(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)")
SPEC = re.compile(r"\bspec(?:ification)?\s*(?:§|[\w-]+\.md)|arm_and_continuum\.md"
                  r"|(?<![\w/\[])(?<!\]\()(?:cartpole|double_pendulum)\.md")
PAPER_SECTION = re.compile(r"paper \d{3}\s*$")
# How far a section may follow its page within one clause: no sentence or clause break between them.
CLAUSE_GAP = re.compile(r"^[^;\n]{0,80}$")


def scanned_files():
    for entry in SCANNED:
        path = ROOT / entry
        candidates = [path] if path.is_file() else sorted(path.rglob("*")) if path.is_dir() else []
        for file in candidates:
            if file.is_file() and file.suffix in TEXT_SUFFIXES and "__pycache__" not in file.parts and file != THIS:
                yield file


CITABLE_PAGES = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")
                       if str(p.relative_to(ROOT)).startswith(CITABLE))
FILES = {str(f.relative_to(ROOT)): f.read_text(encoding="utf-8", errors="replace") for f in scanned_files()}


@functools.cache
def headings(page: str) -> tuple[set[str], list[str]]:
    """The section numbers and the heading texts (lower case, without backticks) of a docs page."""
    text = (ROOT / page).read_text(encoding="utf-8")
    numbers, names = set(), []
    for number, name in HEADING.findall(text):
        if number:
            numbers.add(number)
        names.append(name.replace("`", "").strip().lower())
    return numbers, names


def controller_files_pending(relative: str) -> bool:
    return not CONTROLLER_PAGES.is_dir() and relative.startswith(CONTROLLER_FILES)


def resolve(relative: str, reference: str) -> str | None:
    """The docs page (``docs/...md``) a reference in file ``relative`` means, or None if it is none.

    ``docs/x.md`` is itself; in a docs page a relative path is relative to the page (a bare name
    that is no page there is an output file's name, such as ``comparison.md``); elsewhere a
    bare name is the one citable page of that name (a controller page before it exists).
    """
    if reference.startswith("docs/"):
        return reference
    if relative.startswith("docs/") and relative.endswith(".md"):
        path = posixpath.normpath(posixpath.join(posixpath.dirname(relative), reference))
        if "/" not in reference and not (ROOT / path).is_file():
            return None  # a bare file name in prose is an output (comparison.md, summary.md); links are checked below
        return path if path.startswith("docs/") else None
    if posixpath.basename(reference) == "README.md" or reference.startswith("../"):
        return None
    matches = [page for page in CITABLE_PAGES if page == f"docs/{reference}" or page.endswith("/" + reference)]
    if len(matches) == 1:
        return matches[0]
    if reference in CONTROLLER_NAMES:
        return f"docs/controllers/{reference}"
    return None


def cited_pages(relative: str, text: str):
    """``(page, start, end)`` of every docs page the text cites."""
    found = []
    for m in PAGE.finditer(text):
        page = resolve(relative, m.group(0))
        if page is not None:
            found.append((page, m.start(), m.end()))
    return found


def section_owner(relative: str, text: str, position: int, pages) -> str | None:
    """The page a ``§`` at ``position`` refers to (see the module docstring), or None."""
    before = [p for p in pages if p[2] <= position]
    if before:
        page, _, end = before[-1]
        gap = text[end:position]
        if CLAUSE_GAP.match(gap) and ". " not in gap:
            return page
    if relative.startswith("docs/") and relative.endswith(".md"):
        return relative
    return before[-1][0] if before else None


def test_nothing_points_outside_the_repository():
    found = [f"{name}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}"
             for name, text in FILES.items() for m in OUTSIDE.finditer(text)]
    assert not found, "references to files outside the repository:\n" + "\n".join(found)


def test_nothing_cites_the_specification_the_docs_replace():
    found = [f"{name}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}"
             for name, text in FILES.items() if not controller_files_pending(name) for m in SPEC.finditer(text)]
    assert not found, "citations of the specification instead of docs/:\n" + "\n".join(found)


def test_every_cited_docs_page_exists():
    missing = []
    for name, text in FILES.items():
        for page, start, _ in cited_pages(name, text):
            pending = page.startswith("docs/controllers/") and not CONTROLLER_PAGES.is_dir()
            if not (ROOT / page).is_file() and not pending and "<" not in page:
                missing.append(f"{name}:{text.count(chr(10), 0, start) + 1}: {page}")
    assert not missing, "cited pages that do not exist:\n" + "\n".join(dict.fromkeys(missing))


def test_every_markdown_link_between_pages_resolves():
    broken = []
    for name, text in FILES.items():
        if not name.endswith(".md"):
            continue
        for match in LINK.finditer(text):
            target = (ROOT / name).parent / match.group(1)
            pending = "controllers/" in match.group(1) and not CONTROLLER_PAGES.is_dir()
            if "://" not in match.group(1) and not target.is_file() and not pending:
                broken.append(f"{name}: {match.group(1)}")
    assert not broken, "links to pages that do not exist:\n" + "\n".join(dict.fromkeys(broken))


def test_every_cited_section_is_a_heading_of_its_page():
    wrong = []
    for name, text in FILES.items():
        if controller_files_pending(name):
            continue
        pages = cited_pages(name, text)
        for match in SECTION.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            if PAPER_SECTION.search(text[max(0, match.start() - 12):match.start()]):
                continue  # a paper's own section, not ours
            owner = section_owner(name, text, match.start(), pages)
            if owner is None:
                wrong.append(f"{name}:{line}: §{match.group(1)} cites no docs page")
                continue
            if not (ROOT / owner).is_file():
                if not (owner.startswith("docs/controllers/") and not CONTROLLER_PAGES.is_dir()):
                    wrong.append(f"{name}:{line}: §{match.group(1)} of a missing page {owner}")
                continue
            if match.group(1) not in headings(owner)[0]:
                wrong.append(f"{name}:{line}: {owner} has no section {match.group(1)}")
    assert not wrong, "sections cited that do not exist:\n" + "\n".join(wrong)


def test_every_heading_named_after_a_page_exists():
    wrong = []
    for name, text in FILES.items():
        for page, _, end in cited_pages(name, text):
            quoted = QUOTED.match(text[end:end + 120])
            if not quoted or not (ROOT / page).is_file():
                continue
            phrase = quoted.group(1).replace("`", "").strip().lower()
            if not any(phrase in heading for heading in headings(page)[1]):
                wrong.append(f"{name}: {page} has no heading {quoted.group(1)!r}")
    assert not wrong, "headings cited that do not exist:\n" + "\n".join(wrong)


def test_the_docs_index_links_every_page():
    index = (ROOT / "docs" / "README.md").read_text(encoding="utf-8")
    linked = {posixpath.normpath(posixpath.join("docs", target)) for target in LINK.findall(index)}
    pages = {str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")} - {"docs/README.md"}
    assert not pages - linked, f"pages missing from docs/README.md: {sorted(pages - linked)}"


def test_the_checks_catch_what_they_are_for():
    # Sections belong to the page of their clause, else the docs page itself, else the file's last page.
    text = "see docs/models/cartpole.md §5 and §99; docs/metrics.md §2. Later §7"
    pages = cited_pages("x.py", text)
    owners = [section_owner("x.py", text, m.start(), pages) for m in SECTION.finditer(text)]
    assert owners == ["docs/models/cartpole.md", "docs/models/cartpole.md", "docs/metrics.md", "docs/metrics.md"]
    assert section_owner("x.py", "no page here: §3.7", 14, []) is None
    assert SPEC.search("(spec §3.7, A1)") and SPEC.search("spec cartpole.md") and SPEC.search("(arm_and_continuum.md §6.4)")
    assert not SPEC.search("docs/models/cartpole.md §6") and not SPEC.search("spec = cls.parameters[name]")
    assert "99" not in headings("docs/models/cartpole.md")[0] and "5" in headings("docs/models/cartpole.md")[0]
    assert OUTSIDE.search("../" + "shared/spec/cartpole.md") and not OUTSIDE.search("--seeds 10")
    assert section_owner("docs/metrics.md", "Text. Later §2", 12, []) == "docs/metrics.md"


IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
ANCHORED = re.compile(r"\]\(([^)#\s]+\.md)#([^)\s]+)\)")


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.replace("`", "").strip().lower()).replace(" ", "-")


def test_every_figure_shown_exists():
    missing = [f"{name}: {target}" for name, text in FILES.items() if name.endswith(".md")
               for target in IMAGE.findall(text)
               if "://" not in target and not ((ROOT / name).parent / target).is_file()]
    assert not missing, "figures shown that do not exist:\n" + "\n".join(missing)


def test_every_section_the_readme_links_is_a_heading_of_its_page():
    # The front page sends readers to sections of the docs pages (issue 29): each anchor must be one.
    wrong = []
    for page, target in ANCHORED.findall(FILES["README.md"]):
        text = (ROOT / page).read_text(encoding="utf-8")
        if target not in {anchor(name) for _, name in HEADING.findall(text)}:
            wrong.append(f"README.md: {page}#{target}")
    assert not wrong, "sections linked that are no heading of their page:\n" + "\n".join(wrong)


def test_the_readme_reproduction_summary_is_the_generated_one():
    # README.md copies the verdicts of docs/reproduction/README.md (written by `fuzzy-sm reproduce
    # --paper all`), less the titles and the links: a reproduction that changes a verdict must change it.
    def rows(text: str, header: str) -> list[list[str]]:
        lines = text.splitlines()
        start = next(i for i, line in enumerate(lines) if line.startswith(header))
        table = []
        for line in lines[start + 2:]:
            if not line.startswith("|"):
                break
            table.append([cell.strip() for cell in line.strip().strip("|").split("|")])
        return table

    generated = rows((ROOT / "docs" / "reproduction" / "README.md").read_text(encoding="utf-8"), "| paper | title |")
    shown = rows(FILES["README.md"], "| paper | verdict |")
    assert len(generated) == 5 and [[row[0]] + row[2:7] for row in generated] == [
        [re.sub(r"^\[(\d{3})\]\(docs/reproduction/\1\.md\)$", r"\1", row[0])] + row[1:] for row in shown]
    assert anchor("The trajectory's rate, and the folder's size") == "the-trajectorys-rate-and-the-folders-size"
