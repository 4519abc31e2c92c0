"""Bad input and errors of every seamctl subcommand (issue 16): each gets one
line on stderr naming what is wrong, the documented exit status
(docs/tools.md, "Exit statuses"), no traceback and no partial output file."""

from __future__ import annotations

import csv
import gzip
import os
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from frames import known_frames
from seamctl import cli, cliargs

ROOT = Path(__file__).resolve().parents[2]


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """cli.main in-process: (exit status, stdout, stderr); argparse's exit counts."""
    try:
        code = cli.main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def write_log(path: Path, db, lines_between: dict[int, str] | None = None, n: int = 3) -> list[str]:
    """A candump -L log of known frames (one per line), with extra raw lines
    inserted before frame index i (`lines_between`); returns the lines."""
    out = []
    for i, (_, _, m) in enumerate(known_frames(db, n=n)):
        if lines_between and i in lines_between:
            out.append(lines_between[i])
        out.append(f"({1000 + i * 0.01:.6f}) vcan0 {m.arbitration_id:03X}##{1}{m.data.hex().upper()}")
    path.write_text("\n".join(out) + "\n")
    return out


# ---- decode ---------------------------------------------------------------------------------


def test_decode_into_a_closed_pipe_exits_quietly(db, tmp_path):
    log = tmp_path / "big.log"
    write_log(log, db, n=60)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tools"))
    proc = subprocess.Popen([sys.executable, "-m", "seamctl.cli", "decode", str(log)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, bufsize=0)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)          # like `| head -c 10`: read a little, then close the pipe
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == cliargs.EXIT_BROKEN_PIPE
    assert "Traceback" not in err and "BrokenPipeError" not in err, err


def test_a_garbage_line_is_named_skipped_and_counted(db, tmp_path, capsys):
    log = tmp_path / "g.log"
    write_log(log, db, {2: "this is no frame", 4: "(1000.5) vcan0 FFFFFFFFFFFF#00"}, n=3)
    out = tmp_path / "g.csv"
    code, _, err = run(["decode", str(log), "-o", str(out)], capsys)
    assert code == 0
    assert "g.log:3: not a candump -L line" in err and "'this is no frame': skipped" in err
    # 12 hex digits: neither an 11-bit nor a 29-bit ID (python-can alone calls it an error frame)
    assert "g.log:6: CAN ID 'FFFFFFFFFFFF' is not 3 hex digits (11-bit) or 8 (29-bit): skipped" in err
    assert "error frame" not in err
    assert "skipped 2 bad (2 unreadable line)" in err
    frames = known_frames(db, n=3)
    rows = list(csv.DictReader(out.open()))
    assert [r["message"] for r in rows] == [name for name, _, _ in frames]     # nothing else lost
    code, _, _ = run(["decode", str(log), "-o", str(out), "--strict", "-q"], capsys)
    assert code == cliargs.EXIT_FAILED


def test_a_line_that_is_not_utf8_is_a_bad_line(db, tmp_path, capsys):
    log = tmp_path / "u.log"
    lines = write_log(log, db, n=2)
    log.write_bytes(lines[0].encode() + b"\n(1000.1) vc\xffan0 200##1AB\n" + "\n".join(lines[1:]).encode() + b"\n")
    code, out, err = run(["decode", str(log), "-q"], capsys)
    assert code == 0 and "u.log:2: not UTF-8 text: skipped" in err
    assert len(list(csv.DictReader(out.splitlines()))) == len(lines)


def test_a_failed_decode_leaves_no_file(db, tmp_path, capsys):
    frames = write_log(tmp_path / "ok.log", db, n=40)
    good = gzip.compress(("\n".join(frames) + "\n").encode())
    bad = tmp_path / "cut.log.gz"
    bad.write_bytes(good[: len(good) * 2 // 3])          # a truncated gzip stream: rows first, then an error
    out = tmp_path / "cut.csv"
    code, _, err = run(["decode", str(bad), "-o", str(out)], capsys)
    assert code == cliargs.EXIT_USAGE
    line = one_line(err)
    assert line.startswith(f"seamctl decode: {bad}: not a readable LOG log") and "cut.csv not written" in line
    assert not out.exists() and list(tmp_path.glob(".cut.csv*")) == []     # no partial file, no temporary
    out.write_text("older,result\n")
    run(["decode", str(bad), "-o", str(out)], capsys)
    assert out.read_text() == "older,result\n"                             # an older file is left alone


@pytest.mark.parametrize("name, content", [("x.log.gz", b"not gzip at all"), ("x.blf", b"LOGG garbage"),
                                           ("x.blf.gz", gzip.compress(b"LOGG nonsense"))])
def test_corrupt_files_are_one_line_errors(tmp_path, capsys, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    out = tmp_path / "o.csv"
    code, _, err = run(["decode", str(path), "-o", str(out)], capsys)
    assert code == cliargs.EXIT_USAGE and str(path) in one_line(err)
    assert not out.exists()
    code, _, err = run(["plot", str(path), "-o", str(tmp_path / "plots")], capsys)
    assert code == cliargs.EXIT_USAGE and str(path) in one_line(err)


def test_a_directory_is_not_a_log(tmp_path, capsys):
    code, _, err = run(["decode", str(tmp_path)], capsys)
    assert code == cliargs.EXIT_USAGE and one_line(err) == f"seamctl decode: {tmp_path}: is a directory, not a log file"
    code, _, err = run(["plot", str(tmp_path), "-o", str(tmp_path / "p")], capsys)
    assert code == cliargs.EXIT_USAGE and "is a directory" in one_line(err)


def test_decode_output_must_be_a_file_in_a_directory(db, tmp_path, capsys):
    log = tmp_path / "a.log"
    write_log(log, db)
    code, _, err = run(["decode", str(log), "-o", str(tmp_path)], capsys)
    assert code == cliargs.EXIT_USAGE and "is a directory" in one_line(err)
    code, _, err = run(["decode", str(log), "-o", str(tmp_path / "no" / "x.csv")], capsys)
    assert code == cliargs.EXIT_USAGE and "no such directory" in one_line(err)


def test_max_reports_takes_a_count(db, tmp_path, capsys):
    log = tmp_path / "a.log"
    write_log(log, db, {1: "junk", 2: "more junk"})
    code, _, err = run(["decode", str(log), "--max-reports", "-1"], capsys)
    assert code == cliargs.EXIT_USAGE
    assert one_line(err) == ("seamctl decode: --max-reports: expected a number of reports >= 0, got '-1' "
                             "(see seamctl decode --help)")
    code, _, err = run(["decode", str(log), "--max-reports", "1", "-q"], capsys)
    assert code == 0 and err.count(": skipped") == 1 and "1 more bad frames not shown" in err


# ---- plot, run, model, status ------------------------------------------------------------------


def test_plot_into_an_existing_file(db, tmp_path, capsys):
    log = tmp_path / "a.log"
    write_log(log, db)
    target = tmp_path / "taken"
    target.write_text("")
    code, _, err = run(["plot", str(log), "-o", str(target)], capsys)
    assert code == cliargs.EXIT_USAGE and "exists and is not a directory" in one_line(err)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "soon"])
def test_run_heartbeat_is_a_positive_number(tmp_path, capsys, value):
    code, _, err = run(["run", str(ROOT / "tools/examples/plane.task"), "--dry-run", "--heartbeat", value], capsys)
    assert code == cliargs.EXIT_USAGE
    assert one_line(err) == (f"seamctl run: --heartbeat: expected a positive number of seconds, got {value!r} "
                             "(see seamctl run --help)")


@pytest.mark.parametrize("suffix, text", [(".json", "[" * 100000 + "]" * 100000),
                                          (".task", "a = " + "[" * 100000 + "]" * 100000)])
def test_a_deeply_nested_task_file(tmp_path, capsys, suffix, text):
    task = tmp_path / f"deep{suffix}"
    task.write_text(text)
    code, _, err = run(["run", str(task), "--dry-run"], capsys)
    assert code == cliargs.EXIT_USAGE and str(task) in one_line(err)


def test_model_indent_is_bounded(capsys):
    code, out, err = run(["model", "--indent", "999999999"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""
    assert one_line(err).startswith("seamctl model: --indent: expected a number of spaces from 0 to 16")


@pytest.mark.parametrize("option", ["--timeout", "--refresh"])
def test_status_times_are_finite(channel, capsys, option):
    code, _, err = run(["status", "-i", "virtual", "-c", channel, "--once", option, "nan"], capsys)
    assert code == cliargs.EXIT_USAGE and f"{option}: expected a positive number of seconds" in one_line(err)


@pytest.mark.parametrize("argv", [["log", "-o", "x.log", "--duration", "nan"], ["log", "-o", "x.log", "--count", "0"],
                                  ["run", "x.task", "--progress", "-2"], ["log", "-o", "x.log", "-b", "fast"]])
def test_numbers_are_checked_by_one_validator(capsys, argv):
    code, _, err = run(argv, capsys)
    assert code == cliargs.EXIT_USAGE and "expected" in one_line(err)


# ---- input files: kvconf's limits (issue 15) -----------------------------------------------------

PLANE_TASK = (ROOT / "tools/examples/plane.task").read_text()


def test_dev_zero_is_refused_at_once(capsys):
    # first in a process of its own, so that a reader that never ends fails the test instead of hanging it
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tools"))
    proc = subprocess.run([sys.executable, "-m", "seamctl.cli", "run", "/dev/zero", "--dry-run"], env=env,
                          capture_output=True, text=True, timeout=20)
    assert proc.returncode == cliargs.EXIT_USAGE and "/dev/zero:1: NUL byte" in one_line(proc.stderr)
    t0 = time.monotonic()
    code, out, err = run(["run", "/dev/zero", "--dry-run"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""
    assert one_line(err) == "seamctl run: /dev/zero:1: NUL byte in column 1 (not a text file?)"
    code, out, err = run(["model", "--input", "/dev/zero"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""
    assert one_line(err) == "seamctl model: --input: /dev/zero:1: NUL byte in column 1 (not a text file?)"
    assert time.monotonic() - t0 < 2.0


@pytest.mark.parametrize("name, content, message", [
    # a NUL byte at the start of a line must not drop the line
    ("nul.task", PLANE_TASK.replace("\nforce_max = 40", "\n\0force_max = 1e6"),
     f":{PLANE_TASK[:PLANE_TASK.index('force_max = 40')].count(chr(10)) + 1}: NUL byte in column 1"),
    ("mid.task", "[task]\nname = \"a\0b\"\n", ":2: NUL byte in column 10"),
    ("huge.task", PLANE_TASK + "# a comment line\n" * 70000, ": file larger than 1048576 bytes"),
    ("nul.py", "print('hi')\n\0\n", ":2: NUL byte in column 1"),
])
def test_a_task_file_that_is_not_text(tmp_path, capsys, name, content, message):
    task = tmp_path / name
    task.write_bytes(content.encode())
    code, out, err = run(["run", str(task), "--dry-run"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""
    assert one_line(err).startswith(f"seamctl run: {task}{message}")


@pytest.mark.parametrize("old, new, message", [
    ("force_max = 40", "force_max = 1e999", "step 2 (configure): force_max: 1e999 is too large for a double (overflow)"),
    ("force_max = 40", "force_max = 1e-400",
     "step 2 (configure): force_max: 1e-400 is nonzero but below the smallest double (underflow)"),
    ("forces = [6]", "forces = [6, -5e-324]",
     "step 2 (configure): forces[1]: -5e-324 is nonzero but below the smallest double (underflow)"),
    ("model = 1", "model = 12345678901234567890123",
     "step 2 (configure): model: 12345678901234567890123 is outside [-9223372036854775808, 9223372036854775807]"),
    ("timeout = 30", "timeout = 1E+999", "task.timeout: 1E+999 is too large for a double (overflow)"),
])
def test_task_numbers_that_do_not_fit(tmp_path, capsys, old, new, message):
    assert old in PLANE_TASK
    task = tmp_path / "n.task"
    task.write_text(PLANE_TASK.replace(old, new, 1))
    code, out, err = run(["run", str(task), "--dry-run"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""      # refused before the first step
    assert one_line(err).startswith(f"seamctl run: {task}: {message}")


def test_json_task_numbers_and_a_huge_model_input(tmp_path, capsys):
    task = tmp_path / "t.json"
    task.write_text('{"step": [{"do": "hold", "duration": 1e-400}]}')
    code, out, err = run(["run", str(task), "--dry-run"], capsys)
    assert code == cliargs.EXIT_USAGE and out == ""
    assert one_line(err) == (f"seamctl run: {task}: step 1 (hold): duration: 1e-400 is nonzero but below the "
                             "smallest double (underflow)")
    # (seamctl model hands 1e999 to the core on purpose, which answers SC_ERR_NONFINITE_INPUT: tests/py)
    doc = tmp_path / "m.json"
    doc.write_bytes(b'{"contacts": []}' + b" " * (cliargs.MAX_INPUT_BYTES))
    code, out, err = run(["model", "--input", str(doc)], capsys)
    assert code == cliargs.EXIT_USAGE and one_line(err) == (f"seamctl model: --input: {doc}: file larger than "
                                                            f"{cliargs.MAX_INPUT_BYTES} bytes (not a text input?)")


def test_a_huge_number_option_is_shown_cut(capsys):
    code, out, err = run(["model", "--indent", "9" * 5000], capsys)
    line = one_line(err)
    assert code == cliargs.EXIT_USAGE and out == "" and len(line) < 200
    assert line.startswith("seamctl model: --indent: expected a number of spaces from 0 to 16, got '999")


def test_a_text_log_or_truth_log_that_never_ends(db, tmp_path, capsys):
    zero = tmp_path / "zero.log"
    zero.symlink_to("/dev/zero")
    out = tmp_path / "z.csv"
    t0 = time.monotonic()
    code, _, err = run(["decode", str(zero), "-o", str(out)], capsys)
    assert code == cliargs.EXIT_USAGE and not out.exists()
    assert one_line(err).startswith(f"seamctl decode: {zero}:1: line longer than 4096 characters")
    log = tmp_path / "a.log"
    write_log(log, db)
    truth = tmp_path / "zero.truth.jsonl"
    truth.symlink_to("/dev/zero")
    code, _, err = run(["plot", str(log), "--truth", str(truth), "-o", str(tmp_path / "plots")], capsys)
    assert code == cliargs.EXIT_USAGE
    assert f"{truth}:1: line longer than 16384 characters" in one_line(err)
    assert time.monotonic() - t0 < 2.0
