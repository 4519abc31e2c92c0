"""The analysis of the closed loop that tests/tools/test_vcan_tools.py ran
in the microVM (make test-tools-vcan): its bus log and truth log decoded,
plotted and compared with the truth here on the host, where it takes
seconds instead of minutes under the VM's emulation.

Runs when $SEAMCTL_VCAN_ARTIFACTS names the directory of that run (the make
target sets it); there, a missing or unfinished run fails.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from test_vcan_tools import check_closed_loop_artifacts

DIR = os.environ.get("SEAMCTL_VCAN_ARTIFACTS", "")


@pytest.mark.skipif(not DIR, reason="analyses make test-tools-vcan's closed loop (SEAMCTL_VCAN_ARTIFACTS)")
def test_closed_loop_vgroove_logs_decode_plot_and_follow_the_truth(db):
    d = Path(DIR)
    assert (d / "vgroove.done").is_file(), f"{d}: the closed loop did not run to its end in the microVM"
    check_closed_loop_artifacts(db, d)
