"""The log reader and the replay example."""
import json
import os
import subprocess
import sys

import pytest

from conftest import write_rotating_log
from skewmag.log import LogError, read_log

EXAMPLE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples", "replay_log.py")


def test_reader_parses_columns_and_metadata(tmp_path):
    log = read_log(write_rotating_log(tmp_path / "a.csv", rows=10))
    assert len(log) == 10 and log.sensor_count == 3
    assert log.metadata == ["generator: bindings/python/tests/conftest.py", "rate_hz: 100"]
    assert log.heading_ref[3] == pytest.approx(3.6)
    assert log.accel is None


def test_reader_rejects_a_bad_row_with_its_line(tmp_path):
    p = write_rotating_log(tmp_path / "b.csv", rows=5)
    lines = open(p).read().splitlines()
    lines[5] = lines[5].replace(",", ",x", 1)  # line 6: two metadata lines, header, 3rd row
    open(p, "w").write("\n".join(lines) + "\n")
    with pytest.raises(LogError, match=r"b\.csv:6: t is not a number|b\.csv:6: m0x is not a number"):
        read_log(p)


def test_replay_summary_on_a_noisy_rotation(tmp_path):
    p = write_rotating_log(tmp_path / "c.csv", rows=600, noise_ut=0.2)
    done = subprocess.run([sys.executable, EXAMPLE, str(p), "--summary", "--window", "10"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    s = json.loads(done.stdout)
    assert s["samples"] == 600
    # 0.2 µT per axis on a 20 µT horizontal field is ~0.6° per sensor.
    assert 0.05 < s["rmse_deg"] < 1.0 and s["max_abs_err_deg"] < 3.0


def test_replay_prints_one_line_per_set(tmp_path):
    p = write_rotating_log(tmp_path / "d.csv", rows=7)
    done = subprocess.run([sys.executable, EXAMPLE, str(p), "--method", "raw"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 7 and lines[2].startswith("0.020000,2.4")
