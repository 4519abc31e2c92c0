"""The command blocks of README.md and docs/*.md, and how to run one.

A block is a fenced code block whose language is ``sh``, ``bash`` or
``console``. An HTML comment on the line before the fence says how it is
tested:

- none: a fast block, run by tests/docs/test_doc_commands.py (``make test-docs``);
- ``<!-- doc-test: slow -->``: slow or needs the bus (a microVM boot); run by
  tests/integration/test_doc_commands.py (``make test-integration``), in file
  order, so a block may use the files an earlier slow block of its file wrote;
- ``<!-- doc-test: skip: REASON -->``: cannot run here by nature (it creates
  an interface as root, runs until Ctrl-C on a live bus, ...); the REASON is
  required and reported.

A block runs exactly as written: ``bash -e -o pipefail -c BLOCK`` from the
repository root, with ``.venv/bin`` first on PATH (as after
``. .venv/bin/activate``, so ``seamctl`` and ``python`` are the tools') and
HOME a fresh temporary directory (no ``~/.canrc`` of the machine's).
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```(\w*)\s*$")
_MARK = re.compile(r"^<!--\s*doc-test:\s*(slow|skip)\s*(?::\s*(.*?))?\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    file: str      #: relative to the repository
    line: int      #: the fence's line (1-based)
    kind: str      #: "fast", "slow" or "skip"
    reason: str    #: why (skip; optional for slow)
    text: str

    @property
    def id(self) -> str:
        return f"{self.file}:{self.line}"


def blocks() -> list[Block]:
    """Every sh/bash/console block of the documentation, in file order."""
    out = []
    for path in DOCS:
        lines = path.read_text(encoding="utf-8").splitlines()
        i = 0
        while i < len(lines):
            m = _FENCE.match(lines[i])
            if not m:
                i += 1
                continue
            lang, start = m.group(1), i
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            if lang in ("sh", "bash", "console"):
                mark = _MARK.match(lines[start - 1]) if start > 0 else None
                kind, reason = (mark.group(1), mark.group(2) or "") if mark else ("fast", "")
                out.append(Block(str(path.relative_to(ROOT)), start + 1, kind, reason,
                                 "\n".join(lines[start + 1:j]) + "\n"))
            i = j + 1
    return out


def run(block: Block, home: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    """Run `block` as the module doc says."""
    env = dict(os.environ, HOME=str(home), PATH=f"{ROOT / '.venv/bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    env.pop("VIRTUAL_ENV", None)
    return subprocess.run(["bash", "-e", "-o", "pipefail", "-c", block.text], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def failure(block: Block, r: subprocess.CompletedProcess[str]) -> str:
    return (f"{block.id}: exit {r.returncode}\n--- block\n{block.text}--- stdout (end)\n{r.stdout[-3000:]}"
            f"--- stderr (end)\n{r.stderr[-3000:]}")
