"""The Python examples of docs/tutorial.md run as written.

The fenced ``python`` blocks run in order in one namespace (as ``__main__``), in a fresh
interpreter whose working folder is an empty temporary one, with Matplotlib's Agg
backend. A fenced ``toml`` block whose first line is a comment naming a file
(``# robot.toml: ...``) is written to that file first, as the tutorial asks the reader to.
A block right after a line ``<!-- no-test -->`` is skipped (for examples that need
hardware or take long). The printed output is not compared here: the numbers' last digits
may differ across platforms; the docs show what one run printed.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```\n", re.S | re.M)
FILE_COMMENT = re.compile(r"#\s*([\w.-]+\.toml)\s*:")
NO_TEST = "<!-- no-test -->"

# Runs the blocks given as JSON on stdin; prints one line per block run and, on a failure,
# the block's line number and traceback, then exits 1.
RUNNER = r"""
import json, sys, traceback
blocks = json.load(sys.stdin)
ns = {"__name__": "__main__"}
for line, kind, body in blocks:
    if kind == "file":
        with open(line, "w") as fh:
            fh.write(body)
        continue
    try:
        exec(compile(body, f"docs/tutorial.md:{line}", "exec"), ns)
    except BaseException:
        print(f"\nBLOCK FAILED at docs/tutorial.md line {line}:", file=sys.stderr)
        traceback.print_exc()
        sys.exit(1)
    print(f"BLOCK OK {line}", file=sys.stderr)
"""


def tutorial_blocks(markdown: str) -> list[tuple]:
    """``(line, "python", code)`` for each block to run and ``(name, "file", text)`` for
    each TOML file to write, in document order."""
    out = []
    for m in FENCE.finditer(markdown):
        lang, body = m.group(1), m.group(2)
        before = markdown[:m.start()]
        line = before.count("\n") + 1
        first = body.split("\n", 1)[0]
        if lang == "toml" and (named := FILE_COMMENT.match(first)):
            out.append((named.group(1), "file", body))
        elif lang == "python" and not before.rstrip("\n").endswith(NO_TEST):
            out.append((line, "python", body))
    return out


def test_tutorial_blocks_are_found():
    blocks = tutorial_blocks(TUTORIAL.read_text(encoding="utf-8"))
    runnable = [b for b in blocks if b[1] == "python"]
    assert len(runnable) >= 10                      # the tutorial has 16 today
    assert ("robot.toml", "file") in [(b[0], b[1]) for b in blocks]


def test_tutorial_python_blocks_run(tmp_path):
    blocks = tutorial_blocks(TUTORIAL.read_text(encoding="utf-8"))
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", RUNNER], input=json.dumps(blocks),
                          cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    ran = proc.stderr.count("BLOCK OK")
    assert proc.returncode == 0, (
        f"{ran} block(s) ran, then one failed:\n{proc.stderr[-3000:]}\n{proc.stdout[-3000:]}")
    assert ran == sum(1 for b in blocks if b[1] == "python")
