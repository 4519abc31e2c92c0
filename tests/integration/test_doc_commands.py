"""Every slow command block of README.md and docs/*.md runs as written
(``<!-- doc-test: slow -->``; tests/docs/doc_blocks.py says how), in the
order of the files and of the blocks in them: a block may read what an
earlier one wrote (docs/tools.md's examples read the logs of its first
block, `seamctl up vgroove --task --logdir build/run`). The fast blocks run
in tests/docs/test_doc_commands.py."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs"))

import doc_blocks  # noqa: E402

SLOW = [b for b in doc_blocks.blocks() if b.kind == "slow"]


@pytest.mark.parametrize("block", SLOW, ids=lambda b: b.id)
def test_slow_block_runs(block, tmp_path):
    print(f"doc block {block.id}: {block.text.splitlines()[0]}", file=sys.stderr, flush=True)
    r = doc_blocks.run(block, tmp_path, timeout=3600)
    assert r.returncode == 0, doc_blocks.failure(block, r)
