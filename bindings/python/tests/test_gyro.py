"""Gyroscope aiding and the 1.1 output fields through the Python wrapper."""
import math

import skewmag
from conftest import paper_mounting, sensor_fields


def diff(a, b):
    return (a - b + 540.0) % 360.0 - 180.0


def test_new_output_fields_are_exposed():
    f = skewmag.Fusion()
    out = f.update(0.0, sensor_fields(paper_mounting(), 30.0))
    for name in ("heading_sigma_deg", "disturbance_score", "evidence", "evidence_mask",
                 "heading_source", "source_position_m", "source_moment_am2"):
        assert hasattr(out, name), name
    assert len(out.evidence) == skewmag.EVIDENCE_COUNT
    assert len(out.source_position_m) == 3 and len(out.source_moment_am2) == 3
    assert out.heading_source == skewmag.HEADING_FUSION and out.heading_source_name == "fusion"
    assert not out.gyro_aided and not out.source_tracked
    assert skewmag.METHOD_DIPOLE == 3


def test_gyro_aids_the_heading_and_reports_its_sigma():
    # Detection off: a noise-free synthetic field is not what the detector is
    # tuned for (its correlation evidence flags the flat z axis), and this
    # tests the gyro's plumbing, not the detector.
    f = skewmag.Fusion(detection=0)
    m = paper_mounting()
    rate = 12.0  # deg/s
    outs = []
    for i in range(400):
        t = i * 0.01
        outs.append(f.update(t, sensor_fields(m, rate * t), gyro=(0.0, 0.0, math.radians(rate))))
    last = outs[-1]
    assert last.gyro_aided
    assert 0.0 < last.heading_sigma_deg < 2.0
    assert abs(diff(last.magnetic_heading_deg, rate * 3.99)) < 0.5
    # The batch path takes the gyro too and gives the same outputs.
    g = skewmag.Fusion(detection=0)
    batch = g.update_batch([i * 0.01 for i in range(400)],
                           [sensor_fields(m, rate * i * 0.01) for i in range(400)],
                           gyro=[(0.0, 0.0, math.radians(rate))] * 400)
    assert batch[-1].magnetic_heading_deg == last.magnetic_heading_deg
    assert batch[-1].heading_sigma_deg == last.heading_sigma_deg


def test_gyro_aiding_off_ignores_the_rate():
    on, off = skewmag.Fusion(), skewmag.Fusion(gyro_aiding=0)
    m = paper_mounting()
    for i in range(100):
        a = off.update(i * 0.01, sensor_fields(m, 5.0 * i * 0.01), gyro=(0.0, 0.0, 0.1))
        b = on.update(i * 0.01, sensor_fields(m, 5.0 * i * 0.01))
        assert not a.gyro_aided
        assert a.magnetic_heading_deg == b.magnetic_heading_deg


def test_bad_gyro_settings_are_refused():
    import pytest
    with pytest.raises(skewmag.SkewmagError) as e:
        skewmag.Fusion(gyro_mag_sigma_deg=0.0)
    assert e.value.code == skewmag.ERR_OUT_OF_RANGE
    f = skewmag.Fusion()
    with pytest.raises(skewmag.SkewmagError) as e:
        f.update(0.0, sensor_fields(paper_mounting(), 0.0), gyro=(0.0, math.inf, 0.0))
    assert e.value.code == skewmag.ERR_NOT_FINITE
