"""Log readers and replay: real data (MIT Killian Court, from rtb-data) and synthetic logs."""

import gzip
import math
from pathlib import Path

import numpy as np
import pytest

from detector.io import LogFormatError, Scan, infer_format, read_log, write_csv
from detector.replay import main as replay_main
from detector.synthetic import corridor_scan


@pytest.fixture(scope="module")
def killian() -> Path:
    rtbdata = pytest.importorskip("rtbdata")
    return Path(rtbdata.__file__).parent / "data" / "killian.g2o.zip"


@pytest.mark.slow
def test_reads_the_killian_g2o(killian: Path) -> None:
    log = read_log(killian)
    assert log.format.value == "g2o" and log.skipped == 0
    assert len(log.scans) == 3873
    s = log.scans[0]
    assert s.ranges.shape == (180,) and s.range_max == 50.0
    assert s.angles[0] == pytest.approx(-math.pi / 2, abs=1e-6)
    assert s.angles[1] - s.angles[0] == pytest.approx(math.radians(1), abs=1e-6)
    assert s.pose == pytest.approx((1.96, 37.867, -2.01239))  # the VERTEX_SE2 before it


@pytest.mark.slow
def test_replay_on_killian_is_consistent_in_the_world_frame(killian: Path, tmp_path: Path) -> None:
    out = replay_main(
        [
            str(killian),
            "--design-width",
            "1.5",
            "6",
            "--json",
            str(tmp_path / "k.json"),
            "--plot",
            str(tmp_path / "k.png"),
        ]
    )
    assert out["scans"] == 3873
    assert out["both_edges"] / out["scans"] > 0.5
    c = out["world_consistency"]
    assert c["pairs"] > 5000
    assert c["distance_median_m"] < 0.05 and c["angle_median_deg"] < 1.0
    assert 1.8 < out["width_m"]["median"] < 3.5, "Killian's corridors are 2-3 m wide"
    assert (tmp_path / "k.png").stat().st_size > 10_000


def _carmen_lines() -> list[str]:
    lines = ["# CARMEN log", "PARAM robot_width 0.5 host 0"]
    for i in range(5):
        r, _ = corridor_scan(1.5, 1.5, 0.0, fov_deg=179.0, step_deg=1.0, range_max=50.0)
        vals = " ".join(f"{x:.3f}" for x in r)
        lines.append(f"FLASER 180 {vals} {i * 0.5:.2f} 0.0 0.0 {i * 0.5:.2f} 0.0 0.0 {100 + i:.3f} host {100 + i:.3f}")
        lines.append(
            f"ROBOTLASER1 0 -1.570796 3.141593 0.017453 50.0 0.1 0 180 {vals} 0 {i * 0.5:.2f} 0.0 0.0 {i * 0.5:.2f} 0.0 0.0 0 0 0 0 0 {100 + i:.3f} host {100 + i:.3f}"
        )
    lines.insert(4, "FLASER 180 1.0 2.0 oops")  # truncated and corrupt
    return lines


@pytest.mark.parametrize("gz", [False, True])
def test_carmen_reader_counts_corrupt_lines_and_strict_stops(tmp_path: Path, gz: bool) -> None:
    text = "\n".join(_carmen_lines()) + "\n"
    p = tmp_path / ("run.log.gz" if gz else "run.log")
    if gz:
        with gzip.open(p, "wt") as fh:
            fh.write(text)
    else:
        p.write_text(text)
    assert infer_format(p).value == "carmen"
    log = read_log(p)
    assert len(log.scans) == 10 and log.skipped == 1
    assert f"{p}:5" in log.problems[0]
    with pytest.raises(LogFormatError, match=f"{p}:5"):
        read_log(p, strict=True)
    flaser, robot = log.scans[0], log.scans[1]
    np.testing.assert_allclose(flaser.ranges, robot.ranges)
    assert robot.timestamp == pytest.approx(100.0)
    assert log.scans[2].pose == pytest.approx((0.5, 0.0, 0.0))


def test_unknown_format_lists_the_formats(tmp_path: Path) -> None:
    p = tmp_path / "x.txt"
    p.write_text("hello world\n")
    with pytest.raises(LogFormatError, match=r"valid formats: \['carmen', 'g2o', 'rosbag', 'csv'\]"):
        read_log(p)
    with pytest.raises(ValueError, match="valid options"):
        read_log(p, format="pcap")
    with pytest.raises(LogFormatError, match="no such file"):
        read_log(tmp_path / "missing.log")


def test_csv_round_trip_and_bad_rows(tmp_path: Path) -> None:
    r, a = corridor_scan(2.0, 3.0, 0.0)
    scans = [Scan(r + 0.01 * i, a, float(i), (float(i), 0.0, 0.0), 20.0) for i in range(4)]
    p = write_csv(scans, tmp_path / "s.csv", float(a[0]), float(a[1] - a[0]), 20.0)
    log = read_log(p)
    assert len(log.scans) == 4 and log.scans[3].pose == (3.0, 0.0, 0.0)
    np.testing.assert_allclose(log.scans[1].ranges, r + 0.01)
    np.testing.assert_allclose(log.scans[0].angles, a, atol=1e-12)
    with p.open("a") as fh:
        fh.write("5.0,1,2\n")
    assert read_log(p).skipped == 1
    with pytest.raises(LogFormatError, match=r"s.csv:7"):
        read_log(p, strict=True)


def _laser_scan(msg_type, header, ranges: np.ndarray, angles: np.ndarray):
    """A sensor_msgs/LaserScan of a scan, for ROS 1 or 2 (the caller builds the header)."""
    return msg_type(
        header=header,
        angle_min=float(angles[0]),
        angle_max=float(angles[-1]),
        angle_increment=float(angles[1] - angles[0]),
        time_increment=0.0,
        scan_time=0.04,
        range_min=0.05,
        range_max=20.0,
        ranges=np.asarray(ranges, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32),
    )


def test_ros2_bag_of_laser_scans(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    LaserScan = store.types["sensor_msgs/msg/LaserScan"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    r, a = corridor_scan(2.0, 3.0, 0.0)
    bag = tmp_path / "bag"
    with Writer(bag, version=8) as writer:
        conn = writer.add_connection("/scan", LaserScan.__msgtype__, typestore=store)
        for i in range(3):
            msg = _laser_scan(LaserScan, Header(stamp=Time(sec=10 + i, nanosec=0), frame_id="laser"), r + i * 0.01, a)
            writer.write(conn, (10 + i) * 10**9, store.serialize_cdr(msg, LaserScan.__msgtype__))
    log = read_log(bag)
    assert log.format.value == "rosbag" and len(log.scans) == 3
    assert log.scans[2].timestamp == pytest.approx(12.0)
    np.testing.assert_allclose(log.scans[1].ranges, (r + 0.01).astype(np.float32))
    out = replay_main([str(bag)])
    assert out["both_edges"] == 3 and out["world_consistency"] is None


def test_ros1_bag_of_laser_scans(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    LaserScan = store.types["sensor_msgs/msg/LaserScan"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    r, a = corridor_scan(2.0, 3.0, 0.0)
    bag = tmp_path / "scans.bag"
    with Writer(bag) as writer:
        conn = writer.add_connection("/scan", LaserScan.__msgtype__, typestore=store)
        for i in range(2):
            header = Header(seq=i, stamp=Time(sec=5 + i, nanosec=500_000_000), frame_id="laser")
            msg = _laser_scan(LaserScan, header, r, a)
            writer.write(conn, (5 + i) * 10**9, store.serialize_ros1(msg, LaserScan.__msgtype__))
    log = read_log(bag)
    assert log.format.value == "rosbag" and len(log.scans) == 2
    assert log.scans[1].timestamp == pytest.approx(6.5)
    np.testing.assert_allclose(log.scans[0].angles, a, atol=1e-6)


@pytest.mark.slow
def test_replay_video(tmp_path: Path) -> None:
    r, a = corridor_scan(2.0, 3.0, 0.0)
    scans = [Scan(r, a, float(i), (0.5 * i, 0.0, 0.0), 20.0) for i in range(6)]
    p = write_csv(scans, tmp_path / "s.csv", float(a[0]), float(a[1] - a[0]), 20.0)
    out = replay_main([str(p), "--video", str(tmp_path / "v.mp4")])
    assert out["both_edges"] == 6
    assert out["world_consistency"]["distance_median_m"] < 0.01, "a straight drift replayed at known poses"
    video = tmp_path / "v.mp4"
    assert video.stat().st_size > 1000
    import imageio.v3 as iio

    frames = iio.imread(video)
    assert frames.shape[0] == 6 and frames.std() > 1.0


def test_open_hall_gives_no_false_roadway(tmp_path: Path) -> None:
    from mine_nav_env.sim.geometry import polylines_to_segments
    from mine_nav_env.sim.lidar import LidarConfig, scan

    hall = np.array([[0, 0], [40, 0], [40, 30], [0, 30], [0, 0]], dtype=float)
    pillars = [
        np.array([[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1], [x, y]], dtype=float)
        for x in (12, 26)
        for y in (9, 20)
    ]
    segs = polylines_to_segments([hall, *pillars])
    cfg = LidarConfig(range_max=30.0)
    rng = np.random.default_rng(0)
    scans = []
    for i in range(150):
        pose = (float(rng.uniform(8, 32)), float(rng.uniform(8, 22)), float(rng.uniform(-np.pi, np.pi)))
        scans.append(Scan(scan(segs, pose, cfg, rng), cfg.angles, float(i), pose, cfg.range_max))
    p = write_csv(scans, tmp_path / "hall.csv", cfg.angle_min, cfg.angle_increment, cfg.range_max)
    out = replay_main([str(p), "--expect-open"])
    assert out["false_roadway_rate"] < 0.05


def test_replay_with_the_tracked_gate_follows_a_turning_corridor(tmp_path: Path) -> None:
    # the sensor yaws 2 deg per scan from 1 to 41 deg off the corridor; the sensor-fixed gate loses it past 20 deg
    scans = []
    for i in range(21):
        r, a = corridor_scan(2.0, 2.5, math.radians(1.0 + 2.0 * i), sigma=0.01, rng=np.random.default_rng(i))
        scans.append(Scan(r, a, float(i), None, 20.0))
    p = write_csv(scans, tmp_path / "turning.csv", float(a[0]), float(a[1] - a[0]), 20.0)
    sensor = replay_main([str(p)])
    tracked = replay_main([str(p), "--gate", "tracked"])
    assert sensor["gate"] == "sensor" and tracked["gate"] == "tracked"
    assert sensor["both_edges"] == 10 and sensor["no_edges"] == 11  # 1 to 19 deg, then nothing
    assert tracked["both_edges"] == 21
    assert tracked["width_m"]["median"] == pytest.approx(4.5, abs=0.05)


@pytest.mark.slow
def test_replay_video_draws_the_replays_own_results(tmp_path: Path) -> None:
    """The frames show what ``run`` computed (here with the tracked gate): a scan whose edges are
    removed from the result is drawn with none, where re-detecting it would find both."""
    import imageio.v3 as iio

    from detector import DetectorConfig
    from detector.replay import run, video

    r, a = corridor_scan(2.0, 3.0, 0.0)
    scans = [Scan(r, a, float(i), (0.5 * i, 0.0, 0.0), 20.0) for i in range(3)]
    log = read_log(write_csv(scans, tmp_path / "s.csv", float(a[0]), float(a[1] - a[0]), 20.0))
    result = run(log, DetectorConfig(), gate="tracked", progress=False, keep_labels=True)
    assert result.labels is not None and len(result.labels) == 3
    result.lines[1] = 0.0  # no edge in scan 1
    video(result, tmp_path / "v.mp4")
    frames = iio.imread(tmp_path / "v.mp4").astype(int)

    def green(frame: np.ndarray) -> int:  # tab:green: the left edge (and one region's points)
        return int((np.abs(frame - np.array([44, 160, 44])).sum(axis=2) < 60).sum())

    drawn, removed = green(frames[0]), green(frames[1])
    assert drawn == green(frames[2]) and drawn - removed > 300
    with pytest.raises(ValueError, match="keep_labels=True"):
        video(run(log, DetectorConfig(), progress=False), tmp_path / "w.mp4")


def test_replay_finds_a_branch_and_sees_it_in_the_same_place_from_scan_to_scan() -> None:
    from detector import OpeningsConfig
    from detector.config import DetectorConfig
    from detector.io import LogData, LogFormat
    from detector.replay import opening_consistency, run, summarise
    from mine_nav_env.sim.lidar import LidarConfig, scan

    # a 5 m drift along +x with a 5 m branch leaving to the left between x = 20 and x = 25
    segs = np.array(
        [[-5, -2.5, 60, -2.5], [-5, 2.5, 20, 2.5], [25, 2.5, 60, 2.5], [20, 2.5, 20, 30], [25, 2.5, 25, 30]],
        float,
    )
    cfg, rng = LidarConfig(), np.random.default_rng(0)
    poses = [(6.0 + 0.5 * i, 0.3 * math.sin(0.2 * i), 0.02 * math.cos(0.3 * i)) for i in range(30)]
    scans = [Scan(scan(segs, p, cfg, rng), cfg.angles, float(i), p, cfg.range_max) for i, p in enumerate(poses)]
    result = run(
        LogData(Path("synthetic"), LogFormat.CSV, scans), DetectorConfig(), progress=False, openings=OpeningsConfig()
    )
    near = []
    for ops, (x, y, th) in zip(result.openings, poses, strict=True):
        for o in ops:
            c, s = math.cos(th), math.sin(th)
            near.append(
                math.dist((x + c * o.centre[0] - s * o.centre[1], y + s * o.centre[0] + c * o.centre[1]), (22.5, 2.5))
            )
    assert sum(d < 1.0 for d in near) >= 20, "the branch's mouth is seen in most scans"
    c = opening_consistency(result)
    assert c is not None and c["pairs"] >= 40 and c["distance_median_m"] < 0.2
    assert summarise(result)["openings"]["world_consistency"] == c


@pytest.mark.slow
def test_replay_finds_killians_junctions_consistently(killian: Path, tmp_path: Path) -> None:
    out = replay_main([str(killian), "--design-width", "1.5", "6", "--openings", "--openings-min-width", "1.5"])
    o = out["openings"]
    assert o["scans_with_openings"] > 200
    assert o["world_consistency"]["pairs"] > 300 and o["world_consistency"]["distance_median_m"] < 0.2
