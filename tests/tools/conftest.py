"""pytest configuration of the bus-tool tests (tests/tools).

- Makes `seamctl` importable from tools/ (also without `pip install -e tools`)
  and this folder's helpers (`fake_controller`) importable.
- Fixtures: ``db`` (the DBC through cantools), ``channel`` (a fresh name of
  python-can's in-process virtual bus per test, so tests never hear each
  other), ``fake`` (a factory starting a FakeController on that channel),
  ``ctl`` (seamctl.connect on that channel, counters from 0), ``keys``
  (autouse: the session's own key directory in SEAMCTL_KEYS).
- Matplotlib uses the Agg backend (no display).
"""

from __future__ import annotations

import os
import sys
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
for p in (str(HERE), str(ROOT / "tools")):
    if p not in sys.path:
        sys.path.insert(0, p)
os.environ.setdefault("MPLBACKEND", "Agg")

import cantools  # noqa: E402

from fake_controller import FakeController  # noqa: E402

DBC = ROOT / "src" / "protocol" / "seamctl.dbc"


@pytest.fixture(scope="session", autouse=True)
def keys(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """This session's own SecOC keys (seamctl keygen), exported as SEAMCTL_KEYS for
    seamctl.connect and every program a test starts; none is stored."""
    from seamctl import secoc
    d = tmp_path_factory.mktemp("keys") / "k"
    secoc.keygen(d)
    os.environ["SEAMCTL_KEYS"] = str(d)
    return d


@pytest.fixture(scope="session")
def db() -> cantools.database.can.Database:
    return cantools.database.load_file(str(DBC))


@pytest.fixture
def channel() -> str:
    return f"seamctl-test-{uuid.uuid4().hex[:10]}"


@pytest.fixture
def fake(db, channel) -> Iterator[Callable[..., FakeController]]:
    started: list[FakeController] = []

    def make(**kwargs) -> FakeController:
        f = FakeController(db, channel, **kwargs)
        f.start()
        started.append(f)
        return f

    yield make
    for f in started:
        f.stop()


@pytest.fixture
def ctl(channel):
    import seamctl
    c = seamctl.connect(channel, "virtual", counter_start=0, heartbeat_timeout=1.0)
    yield c
    c.close()


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "vcan: needs a live SocketCAN interface (tools/vbus/vbus gives one)")
