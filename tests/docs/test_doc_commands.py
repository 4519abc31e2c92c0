"""Every fast command block of README.md and docs/*.md runs as written
(tests/docs/doc_blocks.py says how blocks are marked and run); every block
that is not run names its reason. The slow ones run in
tests/integration/test_doc_commands.py."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import doc_blocks  # noqa: E402

ALL = doc_blocks.blocks()


def test_blocks_are_found_and_every_skip_has_a_reason():
    assert len(ALL) > 20
    assert {b.file for b in ALL} >= {"README.md", "docs/tools.md", "docs/vbus.md"}
    assert all(b.reason.strip() for b in ALL if b.kind == "skip"), [b.id for b in ALL if b.kind == "skip"]
    assert all(b.text.strip() for b in ALL)


def test_a_marker_is_read_from_the_line_before_the_fence(tmp_path, monkeypatch):
    doc = tmp_path / "x.md"
    doc.write_text("<!-- doc-test: skip: needs root -->\n```sh\nid\n```\n\n```console\necho hi\n```\n"
                   "<!-- doc-test: slow -->\n```bash\nsleep 1\n```\n```python\nprint()\n```\n")
    monkeypatch.setattr(doc_blocks, "DOCS", [doc])
    monkeypatch.setattr(doc_blocks, "ROOT", tmp_path)
    got = [(b.line, b.kind, b.reason, b.text) for b in doc_blocks.blocks()]
    assert got == [(2, "skip", "needs root", "id\n"), (6, "fast", "", "echo hi\n"), (10, "slow", "", "sleep 1\n")]


@pytest.mark.parametrize("block", [b for b in ALL if b.kind == "fast"], ids=lambda b: b.id)
def test_fast_block_runs(block, tmp_path):
    r = doc_blocks.run(block, tmp_path, timeout=300)
    assert r.returncode == 0, doc_blocks.failure(block, r)


@pytest.mark.parametrize("block", [b for b in ALL if b.kind == "skip"], ids=lambda b: b.id)
def test_not_run_here(block):
    pytest.skip(f"{block.id}: {block.reason}")
