"""Readers for recorded 2-D laser logs: CARMEN, g2o with ROBOTLASER1, ROS 1/2 bags, CSV.

``read_log(path)`` infers the format and returns every scan with its timestamp and, when the
log has one, the sensor pose in the world frame. A corrupt or truncated line is reported with
the file and line number: ``strict=True`` raises there, otherwise it is skipped and counted by
reason (``LogData.skipped_by_reason``). Beams that are not a range (NaN, infinite or negative, as
ROS writes a beam with no return) read as no return (``range_max``) and are counted too; a scan
keeps its other beams.

CSV layout (one scan per row)::

    # angle_min=-2.356194, angle_increment=0.008727, range_max=20.0
    timestamp,x,y,theta,r0,r1,...        (x, y, theta optional; then one column per beam)
"""

from __future__ import annotations

import gzip
import io
import math
import re
import zipfile
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np


class LogFormat(StrEnum):
    CARMEN = "carmen"
    G2O = "g2o"
    ROSBAG = "rosbag"
    CSV = "csv"


class LogFormatError(ValueError):
    """A log cannot be read: names the file (and line) and what is wrong."""


@dataclass(frozen=True, eq=False)
class Scan:
    """One laser scan: ranges (m) at angles (rad, sensor frame), and where it was taken."""

    ranges: np.ndarray
    angles: np.ndarray
    timestamp: float
    pose: tuple[float, float, float] | None
    """Sensor pose in the world frame (x m, y m, heading rad), if the log has one."""
    range_max: float


@dataclass
class LogData:
    """What ``read_log`` found."""

    path: Path
    format: LogFormat
    scans: list[Scan] = field(default_factory=list)
    skipped: int = 0
    problems: list[str] = field(default_factory=list)
    """One message per skipped line (file:line: what)."""
    invalid_beams: int = 0
    """Beams that were not a range (NaN, infinite or negative), read as no return."""

    @property
    def skipped_by_reason(self) -> dict[str, int]:
        """How many records were skipped for each reason (the messages without file, line and numbers)."""
        return dict(Counter(reason(p) for p in self.problems).most_common())

    def keep(self, scan: Scan) -> None:
        """Add a scan, its beams that are not a range read as no return; raises ``LogFormatError``
        for a scan whose range limit or beam angles are not numbers."""
        if not (math.isfinite(scan.range_max) and scan.range_max > 0.0):
            raise LogFormatError(f"range_max is not a positive number: {scan.range_max}")
        if not np.isfinite(scan.angles).all():
            raise LogFormatError("the beam angles are not numbers")
        bad = ~np.isfinite(scan.ranges) | (scan.ranges < 0.0)
        if bad.any():
            self.invalid_beams += int(bad.sum())
            scan = Scan(
                np.where(bad, scan.range_max, scan.ranges), scan.angles, scan.timestamp, scan.pose, scan.range_max
            )
        self.scans.append(scan)


def reason(problem: str) -> str:
    """A skipped record's reason: its message without the place (file:line: or message k:) and numbers."""
    text = problem.split(": ", 1)[1] if re.match(r"^.+?:(\d+|\s*message \d+): ", problem) else problem
    text = re.sub(r"^(message \d+: )", "", text)
    return re.sub(r"'[^']*'|-?\d+(\.\d+)?(e[-+]?\d+)?", "N", text).strip()


def _open_text(path: Path) -> tuple[str, list[str]]:
    """(inner name, lines) of a plain, gzipped or single-file zipped text log; a damaged archive
    reads as far as it can (gzip), or raises ``LogFormatError`` (zip)."""
    try:
        return _open_text_raw(path)
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        if path.suffix.lower() == ".gz":
            return path.stem, _partial_gzip(path)
        raise LogFormatError(f"{path}: cannot be read ({exc})") from None


def _partial_gzip(path: Path) -> list[str]:
    """The lines a truncated or damaged gzip file yields before the damage (the last one dropped)."""
    out = bytearray()
    with gzip.open(path, "rb") as fh:
        try:
            while chunk := fh.read(1 << 16):
                out += chunk
        except (OSError, EOFError):
            pass
    lines = out.decode("utf-8", errors="replace").splitlines()
    return lines[:-1]


def _open_text_raw(path: Path) -> tuple[str, list[str]]:
    if path.suffix.lower() == ".zip":
        with zipfile.ZipFile(path) as z:
            names = [n for n in z.namelist() if not n.startswith("__MACOSX") and not n.endswith("/")]
            if len(names) != 1:
                raise LogFormatError(f"{path}: a zipped log must hold exactly one file, found {names}")
            return names[0], z.read(names[0]).decode("utf-8", errors="replace").splitlines()
    if path.suffix.lower() == ".gz":
        with gzip.open(path, "rt", errors="replace") as fh:
            return path.stem, fh.read().splitlines()
    return path.name, path.read_text(errors="replace").splitlines()


def infer_format(path: str | Path) -> LogFormat:
    """Guess the format from the name, or from the first data line."""
    p = Path(path)
    if p.is_dir() or p.suffix.lower() in (".bag", ".db3", ".mcap"):
        return LogFormat.ROSBAG
    inner, lines = _open_text(p)
    suffix = Path(inner).suffix.lower()
    if suffix == ".csv":
        return LogFormat.CSV
    if suffix == ".g2o":
        return LogFormat.G2O
    for line in lines[:2000]:
        tok = line.split(maxsplit=1)
        if not tok or tok[0].startswith("#"):
            continue
        if tok[0] in ("VERTEX_SE2", "EDGE_SE2"):
            return LogFormat.G2O
        if tok[0] in ("FLASER", "RLASER", "ROBOTLASER1", "ODOM", "PARAM", "SYNC", "TRUEPOS"):
            return LogFormat.CARMEN
    raise LogFormatError(f"{path}: unknown log format; valid formats: {[f.value for f in LogFormat]}")


def _floats(tokens: list[str], where: str) -> list[float]:
    try:
        out = [float(t) for t in tokens]
    except ValueError as exc:
        raise LogFormatError(f"{where}: not a number ({exc})") from None
    return out


def _robotlaser1(tok: list[str], where: str) -> Scan:
    head = _floats(tok[1:9], where)
    if len(head) < 8:
        raise LogFormatError(f"{where}: truncated ROBOTLASER1 header")
    start, res, range_max = head[1], head[3], head[4]  # head[2], the field of view, follows from them
    n = int(head[7])
    i = 9
    ranges = _floats(tok[i : i + n], where)
    if len(ranges) != n or n <= 0:
        raise LogFormatError(f"{where}: expected {n} ranges, found {len(ranges)}")
    i += n
    if i >= len(tok):
        raise LogFormatError(f"{where}: truncated after the ranges")
    n_rem = int(_floats([tok[i]], where)[0])
    i += 1 + n_rem
    tail = _floats(tok[i : i + 6], where)
    if len(tail) < 6:
        raise LogFormatError(f"{where}: truncated laser/robot pose")
    stamp = _floats(tok[i + 11 : i + 12], where) if len(tok) > i + 11 else [math.nan]
    r = np.array(ranges)
    return Scan(r, start + res * np.arange(n), stamp[0] if stamp else math.nan, (tail[0], tail[1], tail[2]), range_max)


def _flaser(tok: list[str], where: str) -> Scan:
    if len(tok) < 2:
        raise LogFormatError(f"{where}: truncated FLASER line")
    n = int(_floats([tok[1]], where)[0])
    ranges = _floats(tok[2 : 2 + n], where)
    rest = _floats(tok[2 + n : 2 + n + 6], where)
    if len(ranges) != n or n <= 1 or len(rest) < 6:
        raise LogFormatError(f"{where}: truncated FLASER line (expected {n} ranges and two poses)")
    # CARMEN's FLASER is a 180 deg front scanner: 181/361 readings include both ends
    step = math.pi / (n - 1) if n % 2 else math.pi / n
    stamp = _floats(tok[2 + n + 6 : 2 + n + 7], where) if len(tok) > 2 + n + 6 else [math.nan]
    r = np.array(ranges)
    longest = float(np.max(r[np.isfinite(r)], initial=0.0))
    range_max = 81.9 if longest > 50 else 50.0 if longest > 8.1 else 8.1
    return Scan(r, -math.pi / 2 + step * np.arange(n), stamp[0], (rest[0], rest[1], rest[2]), range_max)


def _read_text(path: Path, fmt: LogFormat, strict: bool) -> LogData:
    _, lines = _open_text(path)
    data = LogData(path, fmt)
    vertex_pose: tuple[float, float, float] | None = None
    for k, line in enumerate(lines, start=1):
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        where = f"{path}:{k}"
        try:
            if tok[0] == "VERTEX_SE2":
                v = _floats(tok[2:5], where)
                if len(v) != 3:
                    raise LogFormatError(f"{where}: truncated VERTEX_SE2")
                vertex_pose = (v[0], v[1], v[2])
            elif tok[0] == "ROBOTLASER1":
                scan = _robotlaser1(tok, where)
                if fmt is LogFormat.G2O and vertex_pose is not None:  # the graph's (optimised) pose
                    scan = Scan(scan.ranges, scan.angles, scan.timestamp, vertex_pose, scan.range_max)
                data.keep(scan)
            elif tok[0] == "FLASER":
                data.keep(_flaser(tok, where))
        except (LogFormatError, ValueError, IndexError) as exc:
            msg = str(exc) if str(exc).startswith(str(path)) else f"{where}: {exc}"
            if strict:
                raise LogFormatError(msg) from None
            data.skipped += 1
            data.problems.append(msg)
    return data


def _read_csv(path: Path, strict: bool) -> LogData:
    _, lines = _open_text(path)
    data = LogData(path, LogFormat.CSV)
    meta: dict[str, float] = {}
    header: list[str] | None = None
    for k, line in enumerate(lines, start=1):
        where = f"{path}:{k}"
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            for part in s[1:].split(","):
                if "=" in part:
                    key, value = part.split("=", 1)
                    try:
                        meta[key.strip()] = float(value)
                    except ValueError:
                        raise LogFormatError(f"{where}: {key.strip()} is not a number: {value.strip()!r}") from None
            continue
        if header is None:
            header = [h.strip() for h in s.split(",")]
            missing = [m for m in ("angle_min", "angle_increment", "range_max") if m not in meta]
            if missing:
                raise LogFormatError(f"{where}: the CSV header comment must give {missing}")
            if header[0] != "timestamp":
                raise LogFormatError(f"{where}: the first column must be 'timestamp', got {header[0]!r}")
            continue
        try:
            vals = _floats(s.split(","), where)
            if len(vals) != len(header):
                raise LogFormatError(f"{where}: {len(vals)} values for {len(header)} columns")
            has_pose = header[1:4] == ["x", "y", "theta"]
            r = np.array(vals[4:] if has_pose else vals[1:])
            angles = meta["angle_min"] + meta["angle_increment"] * np.arange(len(r))
            pose = (vals[1], vals[2], vals[3]) if has_pose else None
            data.keep(Scan(r, angles, vals[0], pose, meta["range_max"]))
        except LogFormatError as exc:
            if strict:
                raise
            data.skipped += 1
            data.problems.append(str(exc))
    return data


def _read_rosbag(path: Path, strict: bool, topic: str | None) -> LogData:
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:  # pragma: no cover - rosbags is a dependency of the dev extras
        raise LogFormatError("reading ROS bags needs the 'rosbags' package (pip install rosbags)") from None
    data = LogData(path, LogFormat.ROSBAG)
    try:
        with AnyReader([path]) as reader:
            conns = [
                c
                for c in reader.connections
                if c.msgtype == "sensor_msgs/msg/LaserScan" and (topic is None or c.topic == topic)
            ]
            if not conns:
                raise LogFormatError(f"{path}: no sensor_msgs/LaserScan messages" + (f" on {topic}" if topic else ""))
            for k, (conn, stamp, raw) in enumerate(reader.messages(connections=conns)):
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                    r = np.asarray(msg.ranges, dtype=np.float64)
                    angles = msg.angle_min + msg.angle_increment * np.arange(len(r))
                    t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                    data.keep(Scan(r, angles, t or stamp * 1e-9, None, float(msg.range_max)))
                except Exception as exc:  # a malformed message: report it with its index
                    if strict:
                        raise LogFormatError(f"{path}: message {k}: {exc}") from None
                    data.skipped += 1
                    data.problems.append(f"{path}: message {k}: {exc}")
    except LogFormatError:
        raise
    except Exception as exc:  # rosbags' reader errors (a damaged or truncated bag) have no common base
        if strict or not data.scans:
            raise LogFormatError(f"{path}: not a readable ROS bag ({type(exc).__name__}: {exc})") from None
        data.skipped += 1
        data.problems.append(f"{path}: message {len(data.scans) + data.skipped}: the bag ends damaged ({exc})")
    return data


def read_log(
    path: str | Path, format: str | LogFormat | None = None, *, strict: bool = False, topic: str | None = None
) -> LogData:
    """Read every scan of a laser log (format inferred when not given)."""
    from mine_nav_common.options import enum_value

    p = Path(path)
    if not p.exists():
        raise LogFormatError(f"{p}: no such file or directory")
    fmt = infer_format(p) if format is None else enum_value(LogFormat, format, "log format")
    if fmt is LogFormat.ROSBAG:
        return _read_rosbag(p, strict, topic)
    if fmt is LogFormat.CSV:
        return _read_csv(p, strict)
    return _read_text(p, fmt, strict)


def write_csv(
    scans: Iterable[Scan], path: str | Path, angle_min: float, angle_increment: float, range_max: float
) -> Path:
    """Write scans in the CSV layout above (with pose columns when every scan has a pose)."""
    scans = list(scans)
    with_pose = all(s.pose is not None for s in scans)
    buf = io.StringIO()
    head = f"angle_min={float(angle_min)!r}, angle_increment={float(angle_increment)!r}, range_max={float(range_max)!r}"
    buf.write(f"# {head}\n")
    n = len(scans[0].ranges) if scans else 0
    cols = ["timestamp"] + (["x", "y", "theta"] if with_pose else []) + [f"r{i}" for i in range(n)]
    buf.write(",".join(cols) + "\n")
    for s in scans:
        row = [s.timestamp, *(s.pose if with_pose else ()), *s.ranges.tolist()]
        buf.write(",".join(repr(float(v)) for v in row) + "\n")
    Path(path).write_text(buf.getvalue())
    return Path(path)


def iter_batches(scans: list[Scan], size: int = 512) -> Iterator[list[Scan]]:
    """Consecutive runs of scans with the same beam count, at most ``size`` long."""
    batch: list[Scan] = []
    for s in scans:
        if batch and (len(batch) >= size or s.ranges.shape != batch[0].ranges.shape):
            yield batch
            batch = []
        batch.append(s)
    if batch:
        yield batch
