"""python-can's conventions for every subcommand that opens a bus (issue 16):
-i/--interface, -c/--channel, --fd, -b/--bitrate, --data-bitrate, --can as
the SocketCAN alias, and python-can's configuration (CAN_INTERFACE,
CAN_CHANNEL, ~/.canrc) where the command line says nothing."""

from __future__ import annotations

import json

import pytest

from seamctl import bus as busmod
from seamctl import cli, cliargs

BUS_COMMANDS = ("log", "run", "status")


@pytest.fixture(autouse=True)
def no_user_config(monkeypatch, tmp_path):
    """No python-can configuration but the test's own (HOME and the CAN_* environment)."""
    monkeypatch.setenv("HOME", str(tmp_path))
    for key in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_BITRATE", "CAN_CONFIG"):
        monkeypatch.delenv(key, raising=False)


def parse(argv: list[str]):
    return cli.build_parser().parse_known_args(argv)[0]


@pytest.mark.parametrize("command", BUS_COMMANDS)
def test_every_bus_command_takes_python_cans_options(command):
    extra = {"log": ["-o", "x.log"], "run": ["x.task"], "status": []}[command]
    args = parse([command, *extra, "-i", "virtual", "-c", "bus7", "--fd", "-b", "500000", "--data-bitrate", "2000000"])
    assert cliargs.bus_config(args) == {"interface": "virtual", "channel": "bus7", "bitrate": 500000,
                                        "data_bitrate": 2000000}
    args = parse([command, *extra, "--interface", "virtual", "--channel", "bus8"])
    assert cliargs.bus_config(args) == {"interface": "virtual", "channel": "bus8"}


def test_can_is_the_socketcan_alias_and_defaults_are_socketcan_vcan0():
    assert cliargs.bus_config(parse(["status", "--can", "can1"])) == {"interface": "socketcan", "channel": "can1"}
    assert cliargs.bus_config(parse(["status", "--can", "x", "-i", "virtual"]))["interface"] == "virtual"
    assert cliargs.bus_config(parse(["status"])) == {"interface": "socketcan", "channel": "vcan0"}


def test_environment_then_config_file(monkeypatch, tmp_path):
    (tmp_path / ".canrc").write_text("[default]\ninterface = virtual\nchannel = fromfile\nbitrate = 250000\n")
    assert cliargs.bus_config(parse(["status"])) == {"interface": "virtual", "channel": "fromfile", "bitrate": 250000}
    monkeypatch.setenv("CAN_CHANNEL", "fromenv")
    assert cliargs.bus_config(parse(["status"]))["channel"] == "fromenv"          # the environment wins over ~/.canrc
    assert cliargs.bus_config(parse(["status", "-c", "fromargs"]))["channel"] == "fromargs"   # the command line over both
    # --can means SocketCAN, whatever the configuration's interface
    assert cliargs.bus_config(parse(["status", "--can", "vcan3"]))["interface"] == "socketcan"


def test_a_task_files_channel_sits_between_command_line_and_configuration(monkeypatch):
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "fromenv")
    task = {"channel": "fromtask", "interface": None}
    assert cliargs.bus_config(parse(["run", "x.task"]), task) == {"interface": "virtual", "channel": "fromtask"}
    assert cliargs.bus_config(parse(["run", "x.task", "-c", "cli"]), task)["channel"] == "cli"


def test_status_reaches_the_bus_from_the_environment(fake, channel, monkeypatch, capsys):
    fake()
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", channel)
    assert cli.main(["status", "--once"]) == 0
    assert json.loads(capsys.readouterr().out)["channel"] == channel


def test_unknown_interfaces_are_one_line_errors(monkeypatch, capsys):
    assert cli.main(["status", "-i", "nosuchbus", "--once"]) == cliargs.EXIT_ENV
    assert capsys.readouterr().err.strip().startswith("seamctl status: unknown python-can interface 'nosuchbus'")
    monkeypatch.setenv("CAN_INTERFACE", "bogus")
    with pytest.raises(busmod.BusError, match=r"CAN_INTERFACE.*bogus"):
        busmod.resolve_bus()


def test_the_api_honours_the_configuration_too(fake, channel, monkeypatch):
    import seamctl
    fake()
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", channel)
    with seamctl.connect(heartbeat_timeout=None) as ctl:
        assert ctl.channel == channel and ctl.status(timeout=2).state == "IDLE"


def test_the_documented_exit_statuses_are_the_codes():
    """docs/tools.md's table lists exactly the statuses of seamctl.cliargs."""
    import re
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[2] / "docs" / "tools.md").read_text()
    table = doc.split("## Exit statuses", 1)[1].split("\n## ", 1)[0]
    documented = [int(c) for c in re.findall(r"^\| (\d+) \|", table, flags=re.M)]
    assert documented == sorted(cliargs.EXIT_STATUS_TEXT)
