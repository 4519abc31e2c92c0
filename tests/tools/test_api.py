"""The scripting API against the fake controller over python-can's virtual
bus: what configure() puts on the wire, the state machine path
(configure, arm, start, wait_for, stop), faults (ControllerFault with the
DBC's reason), timeouts (Timeout saying what was awaited), a silent
controller, streaming, and errors that name the argument."""

from __future__ import annotations

import math
import time

import pytest

import seamctl

S = math.sqrt(0.5)
VGROOVE = dict(model=2, vertices=0b11, normals=[[0, -1, 1], [0, 1, 1]], forces=[8, 8], approach_dir=[0, 0, -2],
               approach_speed=0.02, travel_max=0.05, force_max=40, speed_max=0.05)


def test_configure_puts_the_task_on_the_wire(fake, ctl):
    f = fake()
    ctl.status(timeout=2)
    frames = ctl.configure(**VGROOVE)
    assert [ctl.db.get_message_by_frame_id(m.arbitration_id).name for m in frames] == \
        ["TASK_CONFIG", "TASK_NORMAL", "TASK_NORMAL", "TASK_FORCE"]
    deadline = time.monotonic() + 2
    while len(f.received) < 4 and time.monotonic() < deadline:
        time.sleep(0.01)
    (cfg,), normals, (force,) = f.names("TASK_CONFIG"), f.names("TASK_NORMAL"), f.names("TASK_FORCE")
    assert cfg["model"] == 2 and cfg["vertices"] == 3 and cfg["motion_mode"] == 0
    assert (cfg["approach_x"], cfg["approach_y"], cfg["approach_z"]) == (0, 0, -1)   # normalised
    assert cfg["approach_speed"] == pytest.approx(0.02) and cfg["force_max"] == pytest.approx(40)
    assert [(n["slot"], n["vertex"]) for n in normals] == [(0, 0), (1, 1)]
    assert (normals[0]["ny"], normals[0]["nz"]) == (pytest.approx(-S, abs=1e-4), pytest.approx(S, abs=1e-4))
    assert (force["f1"], force["f2"], force["f3"]) == (8, 8, 0)
    assert f.e2e_errors == []           # every frame sealed: FD, length, CRC, counters +1


def test_vertices_pick_the_slots(fake, ctl):
    f = fake()
    ctl.configure(model=2, vertices=[1, 2], normals=[[0, 0, 1], [1, 0, 0]], approach_dir=[0, 0, -1])
    deadline = time.monotonic() + 2
    while len(f.names("TASK_NORMAL")) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert [(n["slot"], n["vertex"]) for n in f.names("TASK_NORMAL")] == [(0, 1), (1, 2)]
    assert f.names("TASK_CONFIG")[0]["vertices"] == 0b110 and f.names("TASK_FORCE") == []


def test_nominal_task_path(fake, ctl):
    f = fake()
    ctl.reset()
    ctl.configure(**VGROOVE)
    ctl.arm()
    st = ctl.wait_for(state="ARMED", timeout=2)
    assert st.fault == "NONE"
    ctl.start()
    st = ctl.wait_for(state="CONTACT", model=2, timeout=2)
    assert st.made == [0, 1] and st.forces[:2] == (8.0, 8.0)
    rep = ctl.model_report()
    assert rep.setpoints == (8.0, 8.0, 0.0)
    ctl.set_motion(rates=[0, 0, 0, 0.01])
    ctl.wait(0.05)
    (motion,) = f.names("TASK_MOTION")
    assert motion["mode"] == 0 and motion["mask"] == 0b1111 and motion["v4"] == pytest.approx(0.01)
    ctl.stop()
    assert ctl.wait_for(state="IDLE", timeout=2).state == "IDLE"
    assert ctl.status().as_dict()["state"] == "IDLE"
    assert f.e2e_errors == []


def test_start_during_the_tare_runs_after_it(fake, ctl):
    fake(tare_s=0.2)
    ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    ctl.start()                       # the table: START during the tare runs after it
    assert ctl.wait_for(state="CONTACT", timeout=3).model == 1


def test_fault_raises_with_the_reason(fake, ctl):
    fake(scenario="travel_limit")
    ctl.configure(**VGROOVE)
    ctl.arm()
    ctl.wait_for(state="ARMED", timeout=2)
    ctl.start()
    with pytest.raises(seamctl.ControllerFault) as e:
        ctl.wait_for(state="CONTACT", timeout=3)
    assert e.value.reason == "TRAVEL_LIMIT" and e.value.code == 10
    assert "state CONTACT" in str(e.value) and "TRAVEL_LIMIT" in str(e.value)
    assert ctl.wait_for(state="FAULT", timeout=1).fault == "TRAVEL_LIMIT"   # waiting for FAULT itself is fine
    ctl.reset()                       # the stale FAULT status must not be taken for the answer
    assert ctl.wait_for(state="IDLE", timeout=2).fault == "NONE"


def test_invalid_task_is_a_config_fault(fake, ctl):
    fake()
    ctl.configure(model=1, vertices=0b1000, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])   # vertex 3: no such vertex
    ctl.arm()
    with pytest.raises(seamctl.ControllerFault) as e:
        ctl.wait_for(state="ARMED", timeout=2)
    assert e.value.reason == "CONFIG"


def test_abort_and_wait_raise_the_fault(fake, ctl):
    fake()
    ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    ctl.wait_for(state="ARMED", timeout=2)
    ctl.start()
    ctl.wait_for(state="CONTACT", timeout=2)
    ctl.abort()
    with pytest.raises(seamctl.ControllerFault, match="ABORTED"):
        ctl.wait(1.0)


def test_timeout_says_what_was_awaited(fake, ctl):
    fake(scenario="never_arm")
    ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    t0 = time.monotonic()
    with pytest.raises(seamctl.Timeout) as e:
        ctl.wait_for(state="ARMED", timeout=0.3)
    assert 0.25 < time.monotonic() - t0 < 1.0
    assert "waiting for state ARMED" in str(e.value) and "last CTRL_STATUS: state IDLE" in str(e.value)
    assert e.value.awaited == "state ARMED" and e.value.last.state == "IDLE"
    assert not isinstance(e.value, seamctl.ControllerLost)


def test_silent_controller(fake, ctl):
    fake(scenario="silent")
    with pytest.raises(seamctl.Timeout, match="a first CTRL_STATUS"):
        ctl.status(timeout=0.2)
    ctl.heartbeat_timeout = 0.3
    # nothing is sent to a controller that never announced its epoch: a frame cannot be authenticated for it
    with pytest.raises(seamctl.Timeout, match="a first CTRL_STATUS .its epoch authenticates") as e:
        ctl.arm()
    assert "no CTRL_STATUS received yet" in str(e.value) and "seamctl-controller running" in str(e.value)
    assert ctl.frames_sent == 0
    with pytest.raises(seamctl.ControllerLost) as e2:
        ctl.wait_for(state="ARMED", timeout=5)
    assert "no CTRL_STATUS received yet" in str(e2.value)


def test_stream_sends_at_the_rate_and_zeroes(fake, ctl):
    f = fake()
    ctl.configure(model=2, normals=[[0, -1, 1], [0, 1, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    ctl.start()
    ctl.wait_for(state="CONTACT", timeout=2)
    t0 = time.monotonic()
    n = ctl.stream(([0, 0, 0, 0.001 * i] for i in range(1, 21)), rate_hz=100)
    dt = time.monotonic() - t0
    assert n == 20 and 0.18 < dt < 1.0
    time.sleep(0.05)
    motions = f.names("TASK_MOTION")
    assert [round(m["v4"], 6) for m in motions[:20]] == [round(0.001 * i, 6) for i in range(1, 21)]
    assert motions[-1]["v4"] == 0 and motions[-1]["mask"] == 0b1111     # zeroed at the end
    gaps = [b - a for a, b in zip(f.received_at[-21:], f.received_at[-20:])]
    assert sum(gaps) / len(gaps) == pytest.approx(0.01, abs=0.006)
    assert f.e2e_errors == []


def test_stream_raises_on_a_fault(fake, ctl):
    fake()
    ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    ctl.start()
    ctl.wait_for(state="CONTACT", timeout=2)

    def gen():
        for i in range(200):
            if i == 5:
                ctl.abort()
            yield [0, 0, 0, 0.001]
    with pytest.raises(seamctl.ControllerFault, match="ABORTED"):
        ctl.stream(gen(), rate_hz=100)


def test_local_and_distance_set_points(fake, ctl):
    f = fake()
    ctl.set_local(1, ["vx", "wz"], {"vx": 0.01, "wz": -0.2})
    ctl.set_local(0, None, [None, None, None, 0.005, None, None])
    ctl.set_distances([0.01, None, 0.002], mask=None)
    time.sleep(0.1)
    m1, m2, m3 = f.names("TASK_MOTION")
    assert (m1["mode"], m1["slot"]) == (1, 1)
    assert m1["mask"] == (1 << 3) | (1 << 2) and m1["v4"] == pytest.approx(0.01) and m1["v3"] == pytest.approx(-0.2)
    assert (m2["slot"], m2["mask"], m2["v4"]) == (0, 0b1000, pytest.approx(0.005))
    assert (m3["mode"], m3["mask"]) == (2, 0b101)


def test_errors_name_the_argument(fake, ctl):
    fake()
    cases = [
        (dict(VGROOVE, forces=[-1, 8]), "configure(forces[0]): -1 is outside [0, 327.67] N (TASK_FORCE.f1)"),
        (dict(VGROOVE, approach_speed=0.9), "configure(approach_speed): 0.9 is outside [0, 0.65535] m/s"),
        (dict(VGROOVE, vertices=0b111), "configure(vertices): 0b111 selects 3 vertices, model is 2"),
        (dict(VGROOVE, normals=[[0, 0, 1]]), "configure(normals): expected 2 normals"),
        (dict(VGROOVE, normals=[[0, 0, 1], [0, 0]]), "configure(normals[1]): expected 3 numbers, got 2"),
        (dict(VGROOVE, normals=[[0, 0, 0], [0, 0, 1]]), "configure(normals[0]): is zero"),
        (dict(VGROOVE, approach_dir=None), "configure(approach_dir): required for model >= 1"),
        (dict(VGROOVE, model=4), "configure(model): expected the number of contacts 0..3, got 4"),
        (dict(VGROOVE, motion_mode="SIDEWAYS"), "TASK_CONFIG.motion_mode: 'SIDEWAYS' is not one of"),
        (dict(VGROOVE, force_max=1000), "configure(force_max): 1000 is outside [0, 655.35] N"),
    ]
    for kwargs, text in cases:
        with pytest.raises(seamctl.FieldError) as e:
            ctl.configure(**kwargs)
        assert text in str(e.value), (kwargs, str(e.value))
    with pytest.raises(seamctl.FieldError, match=r"set_motion\(rates\[3\]\): 5000 is outside"):
        ctl.set_motion([0, 0, 0, 5000])
    with pytest.raises(seamctl.FieldError, match=r"set_local\(values\): unknown component 'vw'"):
        ctl.set_local(0, None, {"vw": 1})
    with pytest.raises(seamctl.FieldError, match=r"set_local\(slot\): 3 is outside \[0, 2\]"):
        ctl.set_local(3, None, [0.0])
    with pytest.raises(seamctl.FieldError, match=r"wait_for\(state\): 'CONTACTED' is not one of"):
        ctl.wait_for(state="CONTACTED")
    with pytest.raises(seamctl.FieldError, match=r"stream\(rate_hz\)"):
        ctl.stream([[0]], rate_hz=5000)
    assert ctl.frames_sent == 0          # nothing half-sent: every check runs before the first frame


def test_configure_and_program_refused_while_moving(fake, ctl):
    from seamctl.program import Segment
    fake()
    ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    ctl.arm()
    ctl.start()
    ctl.wait_for(state="CONTACT", timeout=2)
    with pytest.raises(seamctl.CommandError, match="in CONTACT"):
        ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
    with pytest.raises(seamctl.CommandError, match="in CONTACT"):
        ctl.load_program([Segment(hold=(0,))])


def test_bad_status_frames_are_rejected(db, channel):
    import can

    from fake_controller import sealed
    with seamctl.connect(channel, "virtual", heartbeat_timeout=None) as ctl:
        with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as peer:
            good = sealed(db, "CTRL_STATUS", 5, state=1)
            bad = bytearray(good.data)
            bad[0] ^= 0x04                        # state 1 -> 5 (FAULT), CRC now wrong
            peer.send(can.Message(arbitration_id=0x200, data=bytes(bad), is_fd=True, is_extended_id=False))
            peer.send(good)
            peer.send(good)                       # a repeat: stale data
            time.sleep(0.2)
        assert ctl.status().state == "ARMED"
        assert ctl.rx_rejected == {"crc": 1, "counter_repeated": 1}
        assert ctl.frames_received["CTRL_STATUS"] == 1


def test_connect_errors_name_the_interface():
    with pytest.raises(seamctl.BusError, match="nosuchcan0"):
        seamctl.connect("nosuchcan0", "socketcan")


# ---- the Controller as a can.Listener ------------------------------------------------------------


def _peer_sends(db, channel, n_status: int, n_model: int, n_other: int) -> None:
    import can

    from fake_controller import sealed
    with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as peer:
        for i in range(max(n_status, n_model, n_other)):
            if i < n_status:
                peer.send(sealed(db, "CTRL_STATUS", i % 256, state=0, f1=7.85))
            if i < n_model:
                peer.send(sealed(db, "CTRL_MODEL", i % 256, sigma=1.5708))
            if i < n_other:
                peer.send(sealed(db, "JOINT_STATE", i % 256, step=i))


def _wait_frames(ctl, n: int) -> None:
    deadline = time.monotonic() + 5
    while sum(ctl.frames_received.values()) < n and time.monotonic() < deadline:
        time.sleep(0.01)


def test_controller_and_a_logger_share_one_notifier(db, channel, tmp_path):
    """A Notifier with the Controller, a BufferedReader and a Logger: all see every frame."""
    import can
    bus = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
    sniffer = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
    ctl = seamctl.Controller(bus, db, notifier=None, owns_bus=False, heartbeat_timeout=None)
    assert isinstance(ctl, can.Listener)
    reader = can.BufferedReader()
    logger = can.Logger(str(tmp_path / "shared.log"))
    notifier = can.Notifier(bus, [ctl, reader, logger], timeout=0.02)
    _peer_sends(db, channel, 120, 80, 50)
    _wait_frames(ctl, 200)
    time.sleep(0.1)
    notifier.stop()                           # calls stop() on every listener: not a TASK_CMD STOP
    seen = []
    while (m := reader.get_message(0)) is not None:
        seen.append(m.arbitration_id)
    logged = [m.arbitration_id for m in can.LogReader(str(tmp_path / "shared.log"))]
    assert ctl.frames_received == {"CTRL_STATUS": 120, "CTRL_MODEL": 80}
    assert seen.count(0x200) == logged.count(0x200) == 120 and len(seen) == len(logged) == 250
    heard = [m.arbitration_id for m in iter(lambda: sniffer.recv(0.1), None)]
    assert len(heard) == 250 and db.get_message_by_name("TASK_CMD").frame_id not in heard and ctl.frames_sent == 0
    with pytest.raises(seamctl.BusError, match="Notifier"):
        ctl.wait_for(state="IDLE", timeout=0.5)
    sniffer.shutdown()
    bus.shutdown()


def test_controller_starts_a_notifier_others_can_join(db, channel):
    import can
    bus = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
    ctl = seamctl.Controller(bus, db, heartbeat_timeout=None)
    reader = can.BufferedReader()
    ctl.notifier.add_listener(reader)
    assert can.Notifier.find_instances(bus) == (ctl.notifier,)
    _peer_sends(db, channel, 30, 30, 0)
    _wait_frames(ctl, 60)
    assert len([m for m in iter(lambda: reader.get_message(0), None)]) == 60
    ctl.close()                                # stops the Notifier it started, shuts the bus down
    assert ctl.notifier.stopped and can.Notifier.find_instances(bus) == ()
    # a Controller made on a bus that a Notifier already reads joins it
    bus2 = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
    n2 = can.Notifier(bus2, [], timeout=0.02)
    ctl2 = seamctl.Controller(bus2, db, heartbeat_timeout=None)
    assert ctl2.notifier is n2 and ctl2 in n2.listeners
    ctl2.close()
    assert ctl2 not in n2.listeners and not n2.stopped
    n2.stop()
    bus2.shutdown()


def test_values_have_the_signals_resolution(db, channel):
    with seamctl.connect(channel, "virtual", heartbeat_timeout=None) as ctl:
        _peer_sends(db, channel, 1, 1, 0)
        st, mo = ctl.status(timeout=2), ctl.model_report(timeout=2)
    # 785 * 0.01 is 7.8500000000000005 in binary floating point: rounded to the DBC's 0.01 N
    assert repr(st.forces[0]) == "7.85" and repr(mo.sigma) == "1.5708"


def test_a_failing_bus_wakes_the_waits_and_stops_the_notifier(db, channel):
    import can
    bus = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)

    def broken(timeout=None):
        raise can.CanOperationError("the adapter went away")
    bus.recv = broken
    ctl = seamctl.Controller(bus, db, heartbeat_timeout=None)
    with pytest.raises(seamctl.BusError, match="receiving failed: the adapter went away"):
        ctl.wait_for(state="IDLE", timeout=2)
    deadline = time.monotonic() + 2
    while not ctl.notifier.stopped and time.monotonic() < deadline:
        time.sleep(0.01)
    assert ctl.notifier.stopped                      # no busy retry loop on a dead bus
    ctl.close()


def test_keepalive_feeds_the_task_heartbeat_while_moving(fake, channel):
    """While the task moves and the script sends nothing, the Controller sends
    TASK_CMD NONE at least every `keepalive` seconds; in IDLE it does not."""
    f = fake()
    with seamctl.connect(channel, "virtual", counter_start=0, heartbeat_timeout=1.0, keepalive=0.1) as c:
        c.configure(**VGROOVE)
        c.arm()
        c.wait_for(state="ARMED", timeout=2)
        time.sleep(0.3)
        assert f.heartbeats == 0            # nothing moves: no heartbeat
        c.start()
        c.wait_for(state="CONTACT", timeout=2)
        before = f.heartbeats
        time.sleep(1.0)
        beats = f.heartbeats - before
        assert 5 <= beats <= 12, beats      # ~ one per 0.1 s of silence
        assert c.heartbeats_sent >= beats
        c.stop()
        c.wait_for(state="IDLE", timeout=5)
        time.sleep(0.2)
        after = f.heartbeats
        time.sleep(0.5)
        assert f.heartbeats == after        # the task is over
    assert f.e2e_errors == []


def test_keepalive_off_and_bad_values(fake, channel):
    f = fake()
    with seamctl.connect(channel, "virtual", counter_start=0, heartbeat_timeout=1.0, keepalive=None) as c:
        c.configure(**VGROOVE)
        c.arm()
        c.wait_for(state="ARMED", timeout=2)
        c.start()
        c.wait_for(state="CONTACT", timeout=2)
        time.sleep(0.5)
        assert f.heartbeats == 0
    with pytest.raises(ValueError, match="keepalive"):
        seamctl.connect(channel, "virtual", keepalive=0)


def test_clear_diag_and_the_new_status_fields(fake, ctl):
    fake()
    st = ctl.status(timeout=2)
    assert (st.rejects, st.reject_reason, st.reject_window, st.reset_refused) == (0, "NONE", 0, "NONE")
    assert "rejects 0" in st.describe()
    ctl.clear_diag()                        # a DBC command: encodes and goes out
