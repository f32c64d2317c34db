"""Every log reader on damaged files: truncated, lines cut mid-number, NaN and negative ranges, wrong
beam counts, a file of another format. A reader keeps every good scan and raises only
``LogFormatError``; ``python -m detector.replay`` reports what it skipped and why, and exits
non-zero only when nothing could be read."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from detector.io import LogFormatError, read_log, write_csv
from detector.replay import main as replay_main
from detector.synthetic import corridor_scan

FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
N_SCANS = 6


def _carmen(g2o: bool) -> str:
    r, _ = corridor_scan(1.5, 1.5, 0.0, fov_deg=179.0, step_deg=1.0, range_max=50.0)
    vals = " ".join(f"{x:.3f}" for x in r)
    lines = ["# a log"]
    for i in range(N_SCANS):
        if g2o:
            lines.append(f"VERTEX_SE2 {i} {i * 0.5:.2f} 0.0 0.0")
            lines.append(
                f"ROBOTLASER1 0 -1.570796 3.141593 0.017453 50.0 0.1 0 180 {vals} 0 {i * 0.5:.2f} 0.0 0.0 "
                f"{i * 0.5:.2f} 0.0 0.0 0 0 0 0 0 {100 + i:.3f} host {100 + i:.3f}"
            )
        else:
            lines.append(
                f"FLASER 180 {vals} {i * 0.5:.2f} 0.0 0.0 {i * 0.5:.2f} 0.0 0.0 {100 + i:.3f} host {100 + i:.3f}"
            )
    return "\n".join(lines) + "\n"


def _csv(path: Path) -> str:
    from detector.io import Scan

    r, a = corridor_scan(2.0, 3.0, 0.0)
    write_csv([Scan(r, a, float(i), (i, 0.0, 0.0), 20.0) for i in range(N_SCANS)], path, a[0], a[1] - a[0], 20.0)
    return path.read_text()


@st.composite
def damage(draw: st.DrawFn, text: str) -> str:
    """The text with one kind of damage."""
    lines = text.splitlines()
    kind = draw(st.sampled_from(["truncate", "cut_line", "nan", "negative", "beams", "drop_line", "garbage"]))
    data = [i for i, line in enumerate(lines) if line and not line.startswith("#") and len(line) > 40]
    k = draw(st.sampled_from(data)) if data else 0
    if kind == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    if kind == "cut_line":
        lines[k] = lines[k][: draw(st.integers(1, len(lines[k]) - 1))]
    elif kind in ("nan", "negative"):
        sep = "," if "," in lines[k] else " "
        tok = lines[k].split(sep)
        j = draw(st.integers(min(len(tok) - 1, 9), len(tok) - 1))
        tok[j] = {"nan": "nan", "negative": "-3.5"}[kind]
        lines[k] = sep.join(tok)
    elif kind == "beams":
        lines[k] = lines[k].replace(" 180 ", " 179 ", 1) if " 180 " in lines[k] else lines[k] + ",1.0"
    elif kind == "drop_line":
        del lines[k]
    else:
        lines.insert(k, draw(st.text(max_size=40)))
    return "\n".join(lines) + "\n"


def _judge(path: Path, fmt: str | None, capsys) -> None:
    """The reader raises only LogFormatError; replay exits 0 with scans, 2 without, and says what it skipped."""
    try:
        log = read_log(path, fmt)
    except LogFormatError:
        log = None
    if log is not None:
        assert all(np.isfinite(s.ranges).all() and (s.ranges >= 0).all() for s in log.scans)
        assert log.skipped == len(log.problems) and sum(log.skipped_by_reason.values()) == log.skipped
    argv = [str(path)] + (["--format", fmt] if fmt else [])
    if log is None or not log.scans:
        with pytest.raises(SystemExit) as stop:
            replay_main(argv)
        assert stop.value.code == 2
        assert "error:" in capsys.readouterr().err
        return
    out = replay_main(argv)
    assert out["scans"] == len(log.scans) and out["skipped_lines"] == log.skipped
    if log.skipped:
        assert "records skipped" in capsys.readouterr().out


@pytest.mark.parametrize("kind", ["carmen", "g2o", "csv"])
@FUZZ
@given(data=st.data())
def test_damaged_text_logs_keep_their_good_scans(tmp_path: Path, capsys, kind: str, data) -> None:
    name = {"carmen": "log.clf", "g2o": "log.g2o", "csv": "log.csv"}[kind]
    text = _csv(tmp_path / "clean.csv") if kind == "csv" else _carmen(kind == "g2o")
    path = tmp_path / name
    path.write_text(data.draw(damage(text)))
    _judge(path, None if kind != "carmen" else "carmen", capsys)


def test_a_log_of_another_format_reads_nothing_and_exits_2(tmp_path: Path, capsys) -> None:
    csv = tmp_path / "log.csv"
    _csv(csv)
    with pytest.raises(SystemExit) as stop:
        replay_main([str(csv), "--format", "carmen"])
    assert stop.value.code == 2 and "no scan could be read" in capsys.readouterr().err


def test_nan_and_negative_ranges_read_as_no_return_and_are_counted(tmp_path: Path) -> None:
    from detector.io import Scan

    r, a = corridor_scan(2.0, 3.0, 0.0)
    r = r.copy()
    r[[3, 7]] = [math.nan, -1.0]
    write_csv([Scan(r, a, 0.0, None, 20.0)], tmp_path / "l.csv", a[0], a[1] - a[0], 20.0)
    log = read_log(tmp_path / "l.csv")
    assert log.invalid_beams == 2 and log.scans[0].ranges[3] == 20.0 and log.scans[0].ranges[7] == 20.0


def _bag(tmp_path: Path, ros1: bool, bad: str | None) -> Path:
    pytest.importorskip("rosbags")
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    LaserScan = store.types["sensor_msgs/msg/LaserScan"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    r, a = corridor_scan(2.0, 3.0, 0.0)
    path = tmp_path / ("scans.bag" if ros1 else "bag")
    if ros1:
        from rosbags.rosbag1 import Writer

        writer_ctx = Writer(path)
    else:
        from rosbags.rosbag2 import Writer

        writer_ctx = Writer(path, version=8)
    with writer_ctx as writer:
        conn = writer.add_connection("/scan", LaserScan.__msgtype__, typestore=store)
        for i in range(N_SCANS):
            ranges = r.astype(np.float32).copy()
            if bad == "nan" and i == 2:
                ranges[:5] = np.nan
            if bad == "negative" and i == 3:
                ranges[10] = -2.0
            header = Header(stamp=Time(sec=5 + i, nanosec=0), frame_id="laser", **({"seq": i} if ros1 else {}))
            msg = LaserScan(
                header=header, angle_min=float(a[0]), angle_max=float(a[-1]), angle_increment=float(a[1] - a[0]),
                time_increment=0.0, scan_time=0.04, range_min=0.05, range_max=20.0, ranges=ranges,
                intensities=np.zeros(0, dtype=np.float32),
            )  # fmt: skip
            raw = (
                store.serialize_ros1(msg, LaserScan.__msgtype__)
                if ros1
                else store.serialize_cdr(msg, LaserScan.__msgtype__)
            )
            writer.write(conn, (5 + i) * 10**9, raw)
    return path


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
@pytest.mark.parametrize("bad", ["nan", "negative", "truncated"])
def test_damaged_bags_keep_their_good_scans(tmp_path: Path, capsys, ros1: bool, bad: str) -> None:
    path = _bag(tmp_path, ros1, bad)
    if bad == "truncated":
        target = path if ros1 else next(path.glob("*.db3"), None) or next(path.glob("*.mcap"))
        raw = target.read_bytes()
        target.write_bytes(raw[: int(0.6 * len(raw))])
    _judge(path, None, capsys)
    if bad != "truncated":
        assert read_log(path).invalid_beams in (5, 1)
