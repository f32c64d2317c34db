"""Configuration of the roadway edge detector."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from mine_nav_common.options import in_range, integer, positive


@dataclass(frozen=True)
class DetectorConfig:
    """Parameters of the RANSAC roadway-edge detector (Bi, Duan & Ren 2020), with units."""

    range_min: float = 0.1
    """Returns at or below this range are invalid, m."""
    range_max: float = 20.0
    """Returns at or beyond this range are invalid (no return), m."""
    curvature_window: int = 5
    """k: curvature of a point from the points k either side of it."""
    curvature_min_baseline: float = 0.15
    """... extended until those neighbours are at least this far away (at most 8k points), m."""
    curvature_threshold_deg: float = 30.0
    """Turning angle above which a point breaks the scan into regions, deg (1-89)."""
    gap_absolute: float = 0.5
    """A jump between neighbouring points larger than gap_absolute + gap_relative * range breaks, m."""
    gap_relative: float = 0.1
    """Range-proportional part of the gap threshold (fraction of the range)."""
    min_region_points: int = 8
    """Regions with fewer points are dropped."""
    inlier_threshold: float = 0.08
    """RANSAC inlier distance to the line, m."""
    max_trials: int = 60
    """RANSAC hypotheses at most, per fit."""
    stop_probability: float = 0.99
    """RANSAC stops once an outlier-free sample has been drawn with this probability."""
    min_inliers: int = 8
    """A line needs at least this many inliers."""
    min_length: float = 1.0
    """A line's inliers must span at least this length, m."""
    min_sample_distance: float = 0.05
    """Hypotheses from two points closer than this are rejected as degenerate, m."""
    heading_tolerance_deg: float = 20.0
    """A region's line is kept only within this angle of the vehicle heading, deg."""
    min_wall_distance: float = 0.3
    """A kept line lies at least this far from the sensor, m."""
    design_width_min: float = 4.0
    """Narrowest roadway design width, m."""
    design_width_max: float = 7.0
    """Widest roadway design width, m: a kept line lies at most this far from the sensor."""
    width_tolerance: float = 0.15
    """Both edges are kept only if their spacing is within the design widths +- this fraction."""
    merge_distance: float = 0.3
    """A kept region joins its side's merge only if its line lies within this of the side's
    dominant line (the nearest with at least 30 % of the side's most inliers), m."""
    merge_angle_deg: float = 5.0
    """... and within this angle of it, deg."""

    def __post_init__(self) -> None:
        positive(
            self,
            "range_min",
            "range_max",
            "curvature_threshold_deg",
            "inlier_threshold",
            "min_length",
            "heading_tolerance_deg",
            "design_width_min",
            "design_width_max",
            "merge_distance",
            "merge_angle_deg",
        )
        positive(self, "curvature_min_baseline", allow_zero=True)
        positive(
            self,
            "gap_absolute",
            "gap_relative",
            "min_sample_distance",
            "min_wall_distance",
            "width_tolerance",
            allow_zero=True,
        )
        for name, lo in (("curvature_window", 1), ("min_region_points", 2), ("max_trials", 1), ("min_inliers", 2)):
            integer(self, name, lo)
        in_range(self, "stop_probability", 0.0, 0.999999)
        in_range(self, "heading_tolerance_deg", 0.0, 90.0)
        in_range(self, "curvature_threshold_deg", 1.0, 89.0)
        if self.range_min >= self.range_max:
            raise ValueError("DetectorConfig.range_min must be < range_max")
        if self.design_width_min > self.design_width_max:
            raise ValueError("DetectorConfig.design_width_min must be <= design_width_max")

    @functools.cached_property
    def as_array(self) -> np.ndarray:
        """The numeric parameters in the order the compiled kernel reads them (cached)."""
        return np.array(
            [
                self.range_min,
                self.range_max,
                self.curvature_window,
                math.radians(self.curvature_threshold_deg),
                self.gap_absolute,
                self.gap_relative,
                self.min_region_points,
                self.inlier_threshold,
                self.max_trials,
                self.stop_probability,
                self.min_inliers,
                self.min_length,
                self.min_sample_distance,
                math.radians(self.heading_tolerance_deg),
                self.min_wall_distance,
                self.design_width_min,
                self.design_width_max,
                self.width_tolerance,
                self.merge_distance,
                math.radians(self.merge_angle_deg),
                self.curvature_min_baseline,
            ],
            dtype=np.float64,
        )
