"""The repository cites only what it contains: no file refers to the model contract that
lives outside it, and every relative markdown link (and its ``#anchor``) resolves."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEXT = {".py", ".md", ".js", ".html", ".css", ".toml", ".txt", ".cfg", ".ini", ".json"}
# the contract's file name, not preceded by a letter or hyphen (servo-model.md is ours)
EXTERNAL_CONTRACT = re.compile(r"(?<![\w-])" + "MODEL" + r"\.md", re.IGNORECASE)
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
NOT_A_FILE = re.compile(r"^([a-z][a-z0-9+.-]*:|//)", re.IGNORECASE)   # http:, mailto:, ...
FILE_NAME = re.compile(r"\.[A-Za-z0-9]+(#.*)?$")   # a target that names a file: x.md#a


def text_files() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder in ("src", "docs", "tests", "examples", "benchmarks"):
        files += [p for p in sorted((ROOT / folder).rglob("*"))
                  if p.is_file() and p.suffix in TEXT and "__pycache__" not in p.parts
                  and p.name != "_generated.py"]
    return files


def github_anchors(markdown: str) -> set[str]:
    """The ``#anchor`` of every heading, as GitHub makes them (lower case, punctuation
    dropped, spaces to hyphens, repeats numbered -1, -2, ...)."""
    seen: dict[str, int] = {}
    anchors = set()
    in_code = False
    for line in markdown.splitlines():
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if in_code or not m:
            continue
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m.group(1))     # links -> their text
        slug = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def test_the_scan_sees_the_documentation():
    names = {p.relative_to(ROOT).as_posix() for p in text_files()}
    assert {"README.md", "docs/conventions.md", "src/rollerblader/__init__.py",
            "tests/test_docs_links.py"} <= names


def test_no_file_cites_the_external_model_contract():
    offenders = []
    for path in text_files():
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if EXTERNAL_CONTRACT.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, ("cite the project's own docs (docs/conventions.md, ...) instead:\n"
                           + "\n".join(offenders))


def broken_links(path: Path, text: str) -> list[str]:
    bad = []
    for n, line in enumerate(text.splitlines(), 1):
        for target in LINK.findall(line):
            if NOT_A_FILE.match(target):
                continue
            if path.suffix != ".md" and not FILE_NAME.search(target):
                continue                          # code such as f[i](t), not a link
            file_part, _, anchor = target.partition("#")
            if file_part:
                candidates = [path.parent / file_part]
                if path.suffix != ".md":          # docstrings may cite from the root
                    candidates.append(ROOT / file_part)
                found = next((c for c in candidates if c.exists()), None)
            else:
                found = path
            where = f"{path.relative_to(ROOT)}:{n}: ]({target})"
            if found is None:
                bad.append(f"{where}: no such file")
            elif anchor and found.suffix == ".md" and anchor not in github_anchors(
                    found.read_text(encoding="utf-8")):
                bad.append(f"{where}: no heading with that anchor")
    return bad


def test_relative_links_resolve():
    offenders = []
    for path in text_files():
        if path == Path(__file__).resolve():
            continue                              # its examples below are broken on purpose
        offenders += broken_links(path, path.read_text(encoding="utf-8"))
    assert not offenders, "broken links:\n" + "\n".join(offenders)


@pytest.mark.parametrize("line, broken", [
    ("see [conventions](conventions.md)", False),
    ("see [x](conventions.md#reference-robot)", False),
    ("see [x](conventions.md#no-such-heading)", True),
    ("see [x](nowhere.md)", True),
    ("see [x](https://example.org/nowhere.md)", False),
    ("![frames](figures/frames.png)", False),
    ("![frames](figures/missing.png)", True),
    ("[x](#conventions-in-brief)", True),        # an anchor of this page (docs/README.md)
])
def test_the_link_check_itself(line, broken):
    doc = ROOT / "docs" / "README.md"
    assert bool(broken_links(doc, line)) is broken


def test_the_contract_check_itself():
    assert EXTERNAL_CONTRACT.search("see " + "MODEL" + ".md section 8")
    assert EXTERNAL_CONTRACT.search("(`" + "model" + ".md` §8)")
    assert not EXTERNAL_CONTRACT.search("see docs/servo-model.md")


def test_anchors_follow_github():
    md = "# The prototype: legs, servos\n## 1. A robot\n## Notes\n## Notes\n"
    assert github_anchors(md) == {"the-prototype-legs-servos", "1-a-robot", "notes",
                                  "notes-1"}
