"""Online running of a twin from a stream of wave samples (no ROS imports).

:class:`TwinRuntime` is the part of the simulator node that is not ROS glue:
it validates incoming elevation samples (:mod:`wec_twin.wave_input`),
resamples them onto the simulation grid, primes the twin once the excitation
impulse response has enough look-ahead, steps it, and keeps the statistics the
node reports on ``/diagnostics``. The replay regression (``wec-twin regress``)
drives the same object, so a bag replays through exactly the node's code path.

Defined behaviours
------------------
* The twin's state time lags the newest wave sample by ``latency_s`` (the
  half-width of the non-causal excitation impulse response).
* Samples rejected by :class:`~wec_twin.wave_input.WaveInputFilter`, or
  older than the last value already placed on the grid (``stale``), are
  counted and dropped.
* Calm water: :meth:`fill_calm` appends still-water values to the grid (the
  node does this when input has been silent for ``wave_timeout_s``); input
  that resumes later continues from there.
* A stamp jumping backwards (bag restarted) resets the twin to rest and
  restarts the grid at the new stamp.
* A solver failure (Newton-Raphson not converging, non-finite state) resets
  the twin to rest at the current time, sets ``status`` to ERROR with the
  reason and counts it; stepping continues with the next input.
"""
from __future__ import annotations

import collections
import time

import numpy as np

from .integrators import ConvergenceError
from .simulation import Twin
from .wave_input import ElevationResampler, WaveInputFilter

OK, WARN, ERROR = 0, 1, 2


class TwinRuntime:
    """A :class:`~wec_twin.simulation.Twin` fed by timestamped elevation samples."""

    def __init__(self, config, db=None, max_gap_s: float = 0.5, max_abs_elevation_m: float = 30.0):
        self.config = config
        self.twin = Twin(config, db, excitation="elevation")
        self.dt_s = self.twin.dt_s
        self.latency_s = self.twin.latency_s
        self.max_gap_s = float(max_gap_s)
        self.filter = WaveInputFilter(max_abs_elevation_m=max_abs_elevation_m)
        self._new_grid(None)
        self.status = OK
        self.status_message = "waiting for wave input"
        self.solver_failures = 0
        self.calm_steps = 0
        self.stale_samples = 0
        self.restarts = 0
        self.steps = 0
        self.step_time_s = collections.deque(maxlen=1000)
        self.last_newton_iterations = 0
        self.last_position_residual_m = 0.0
        self.last_velocity_residual_m_s = 0.0
        self.max_position_residual_m = 0.0

    def _new_grid(self, t0_s):
        self.resampler = ElevationResampler(self.dt_s, t0_s, max_gap_s=self.max_gap_s)
        self.pending = collections.deque()
        self.primed = False

    # ---- input ----------------------------------------------------------------
    def add_sample(self, t_s: float, elevation_m: float) -> str:
        """Offer one wave sample; returns '' if accepted, else the rejection reason."""
        verdict = self.filter.check(t_s, elevation_m)
        if verdict.reason == "restart":
            self.restarts += 1
            self.twin.reset_to_rest()
            self._new_grid(None)
            self.filter.last_t_s = t_s
            verdict.accepted = True
            self.status, self.status_message = WARN, f"wave clock jumped back to t = {t_s:.3f} s: twin reset"
        if not verdict.accepted:
            return verdict.reason
        last = self.resampler.last_sample_time_s
        if last is not None and t_s <= last:
            self.stale_samples += 1
            return "stale"
        self.pending.extend(self.resampler.add(t_s, elevation_m))
        self._maybe_prime()
        return ""

    def fill_calm(self, n_steps: int) -> None:
        """Append ``n_steps`` still-water grid values (no input arriving)."""
        if n_steps <= 0:
            return
        if self.resampler.t0_s is None:
            self.resampler.t0_s = 0.0
        start = self.resampler.next_index
        self.pending.extend([0.0] * n_steps)
        self.resampler.next_index = start + n_steps
        self.resampler._last = (self.resampler.grid_time(start + n_steps - 1), 0.0)
        self.calm_steps += n_steps
        self._maybe_prime()

    def _maybe_prime(self):
        if self.primed or len(self.pending) < self.twin.n_prime:
            return
        values = [self.pending.popleft() for _ in range(self.twin.n_prime)]
        self.twin.prime(np.asarray(values), t0_s=self.resampler.t0_s)
        self.primed = True
        if self.status_message == "waiting for wave input":
            self.status, self.status_message = OK, "running"

    # ---- stepping ---------------------------------------------------------------
    @property
    def steps_available(self) -> int:
        return len(self.pending) if self.primed else 0

    @property
    def sim_time_s(self):
        return self.twin.t_s if self.primed else None

    @property
    def input_time_s(self):
        """Grid time of the newest elevation value (s), or None."""
        if self.resampler.t0_s is None or self.resampler.next_index == 0:
            return None
        return self.resampler.grid_time(self.resampler.next_index - 1)

    def step(self) -> bool:
        """One step if input allows; returns False when no grid value is pending."""
        if not self.steps_available:
            return False
        elevation = self.pending.popleft()
        t0 = time.perf_counter()
        try:
            info = self.twin.step(elevation)
            if not (np.all(np.isfinite(self.twin.integrator.q)) and np.all(np.isfinite(self.twin.integrator.qd))
                    and np.all(np.isfinite(self.twin.integrator.lam))):
                raise FloatingPointError("non-finite state")
        except (ConvergenceError, FloatingPointError, np.linalg.LinAlgError) as exc:
            self.solver_failures += 1
            self.status, self.status_message = ERROR, f"solver failure at t = {self.twin.t_s:.3f} s: {exc}; " \
                                                      f"twin held at rest"
            self.twin.reset_to_rest()
            self.step_time_s.append(time.perf_counter() - t0)
            self.steps += 1
            return True
        self.step_time_s.append(time.perf_counter() - t0)
        self.steps += 1
        self.last_newton_iterations = info.newton_iterations
        self.last_position_residual_m = info.position_residual_m
        self.last_velocity_residual_m_s = info.velocity_residual_m_s
        self.max_position_residual_m = max(self.max_position_residual_m, info.position_residual_m)
        if self.status == ERROR and self.status_message.startswith("solver failure"):
            self.status, self.status_message = WARN, "recovered after a solver failure"
        return True

    def set_pto_damping(self, damping_n_m_s) -> None:
        """Change B_PTO per hinge at run time (raises PtoDamperError with a reason if refused)."""
        limit = self.twin.model.max_stable_pto_damping()
        self.twin.model.pto.set_damping(damping_n_m_s, max_n_m_s=limit)
