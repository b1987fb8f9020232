"""Wave input: validation of elevation samples and resampling onto the simulation grid.

Samples ``(t_s, elevation_m)`` arrive at the gauge at their own rate (the
wave source publishes 50 Hz by default) with arbitrary stamps. The twin needs
one value per simulation step on the grid ``t0 + k dt`` (``t0`` = the first
accepted sample time). :class:`ElevationResampler` interpolates linearly
between consecutive samples, so the same record gives the same grid values in
the ROS node and in a headless run.

Defined behaviour for bad input (:class:`WaveInputFilter`):

* NaN / Inf / ``|eta| > max_abs_elevation_m``: sample rejected.
* stamp not after the previous accepted one (out of order, duplicate):
  sample rejected.
* stamp more than ``max_future_s`` ahead of the previous one: treated as a
  clock jump (see below).
* a gap longer than ``max_gap_s`` between accepted samples: the grid values
  inside the gap are calm water (0 m), with a linear blend over one sample
  period at either end; shorter gaps are bridged linearly.
* stamp jumping backwards by more than ``restart_backwards_s`` (a bag
  restarted): reported as a restart; the caller resets the twin.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


class ElevationResampler:
    """Linear interpolation of irregular samples onto the grid ``t0 + k dt``."""

    def __init__(self, dt_s: float, t0_s: float | None = None, max_gap_s: float = float("inf")):
        self.dt_s = float(dt_s)
        self.t0_s = t0_s
        self.max_gap_s = float(max_gap_s)
        self.next_index = 0
        self._last = None

    def grid_time(self, index: int) -> float:
        return self.t0_s + index * self.dt_s

    def add(self, t_s: float, elevation_m: float) -> list:
        """Add a sample (t strictly increasing); returns the grid values now determined."""
        if self.t0_s is None:
            self.t0_s = float(t_s)
        out = []
        if self._last is None:
            if t_s >= self.t0_s - 1e-12:
                while self.grid_time(self.next_index) <= t_s + 1e-9:
                    out.append(float(elevation_m))
                    self.next_index += 1
            self._last = (float(t_s), float(elevation_m))
            return out
        t_prev, e_prev = self._last
        span = t_s - t_prev
        gap = span > self.max_gap_s
        while True:
            tg = self.grid_time(self.next_index)
            if tg > t_s + 1e-9:
                break
            if gap:
                # calm water inside a long gap, blended back at the new sample
                value = 0.0 if tg < t_s - 1e-9 else float(elevation_m)
            else:
                w = (tg - t_prev) / span
                value = (1.0 - w) * e_prev + w * float(elevation_m)
            out.append(value)
            self.next_index += 1
        self._last = (float(t_s), float(elevation_m))
        return out

    @property
    def last_sample_time_s(self):
        return None if self._last is None else self._last[0]


@dataclass
class SampleVerdict:
    accepted: bool
    reason: str = ""          # '' | 'non_finite' | 'absurd' | 'out_of_order' | 'duplicate' | 'restart' | 'future'


class WaveInputFilter:
    """Accept or reject elevation samples, with counters for diagnostics."""

    def __init__(self, max_abs_elevation_m: float = 30.0, restart_backwards_s: float = 5.0,
                 max_future_s: float = 3600.0):
        self.max_abs_elevation_m = float(max_abs_elevation_m)
        self.restart_backwards_s = float(restart_backwards_s)
        self.max_future_s = float(max_future_s)
        self.last_t_s = None
        self.counts = {"accepted": 0, "non_finite": 0, "absurd": 0, "out_of_order": 0, "duplicate": 0,
                       "restart": 0, "future": 0}

    def check(self, t_s: float, elevation_m: float) -> SampleVerdict:
        if not (math.isfinite(elevation_m) and math.isfinite(t_s)):
            return self._reject("non_finite")
        if abs(elevation_m) > self.max_abs_elevation_m:
            return self._reject("absurd")
        if self.last_t_s is not None:
            if t_s == self.last_t_s:
                return self._reject("duplicate")
            if t_s < self.last_t_s - self.restart_backwards_s:
                self.counts["restart"] += 1
                self.last_t_s = t_s
                return SampleVerdict(False, "restart")
            if t_s < self.last_t_s:
                return self._reject("out_of_order")
            if t_s > self.last_t_s + self.max_future_s:
                return self._reject("future")
        self.last_t_s = t_s
        self.counts["accepted"] += 1
        return SampleVerdict(True)

    def _reject(self, reason: str) -> SampleVerdict:
        self.counts[reason] += 1
        return SampleVerdict(False, reason)
