"""No dead code: vulture (at 60 % confidence) finds nothing unused in the package, apart from
the false positives listed, one by one with the reason, in ``vulture_whitelist.py``."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("vulture")   # the dev (and all) extra

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "rollerblader"
WHITELIST = ROOT / "vulture_whitelist.py"


def vulture(*paths: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vulture", *map(str, paths),
                           "--min-confidence", "60"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_vulture_finds_no_unused_code():
    out = vulture(PACKAGE, WHITELIST)
    assert out.returncode == 0 and not out.stdout.strip(), (
        "unused code (delete it; if it is a false positive, add it to vulture_whitelist.py "
        "with the reason):\n" + out.stdout + out.stderr)


def test_vulture_would_see_an_unused_function(tmp_path):
    # the check above is not vacuous: the same command flags a function nobody calls
    mod = tmp_path / "mod.py"
    mod.write_text("def used():\n    return 1\n\n\ndef forgotten():\n    return 2\n\n\n"
                   "print(used())\n")
    out = vulture(mod)
    assert out.returncode != 0 and "forgotten" in out.stdout and "used'" not in out.stdout


def whitelisted_names() -> list[str]:
    tree = ast.parse(WHITELIST.read_text(encoding="utf-8"))
    return [node.attr for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
            and node.value.id == "_"]


def test_whitelist_entries_still_exist():
    # an entry for a name the package no longer defines would hide nothing, but would
    # mislead: every entry must be defined (def, class, assignment or attribute) in src
    source = "\n".join(p.read_text(encoding="utf-8") for p in PACKAGE.rglob("*.py"))
    names = whitelisted_names()
    assert len(names) >= 10 and len(set(names)) == len(names)
    stale = [n for n in names
             if not re.search(rf"(def|class)\s+{re.escape(n)}\b|\b{re.escape(n)}\s*[:=]"
                              rf"|\.{re.escape(n)}\s*[+]?=", source)]
    assert not stale, f"vulture_whitelist.py lists names the package does not define: {stale}"
