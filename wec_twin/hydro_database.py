"""Hydrodynamic database: the linear potential-flow coefficients of the floats.

Conventions (stated once, here; every other module relies on them)
------------------------------------------------------------------
* Units: SI. Added mass in kg (translation-translation), kg m (translation-
  rotation) and kg m^2 (rotation-rotation); damping likewise per second;
  excitation in N or N m **per metre of incident wave amplitude**.
* Frame: world frame ``world``, x along the wave propagation direction
  (wave direction 0 rad), z up, still water level z = 0.
* Degrees of freedom: for every body, in this order, ``Surge`` (x), ``Heave``
  (z) and ``Pitch`` (rotation about **+y**, the usual BEM/seakeeping
  convention), all about the body's reference point (the float centre: the
  centre of the hemisphere's flat face, at still water level at rest). Note
  that the multibody model's angle is positive about -y; the sign flip is done
  by :mod:`wec_twin.multibody`, not here. DOF names are
  ``<body>__<Surge|Heave|Pitch>``, as Capytaine names the DOFs of joined bodies.
* Time convention: complex amplitudes are defined with ``e^{+i omega t}``,
  i.e. a signal is ``x(t) = Re[X exp(+i omega t)]`` (the WAMIT / WEC-Sim
  convention). Capytaine uses ``e^{-i omega t}``; its values are conjugated on
  load.
* Phase reference: the incident wave elevation is
  ``eta(x, t) = Re[a exp(i(omega t - k x))]`` (crest at x = 0 at t = 0), so the
  excitation of a float away from x = 0 already carries its position's phase.
* Matrices are indexed ``[radiating_dof, influenced_dof]`` as in Capytaine:
  ``F_rad[influenced] = -A[rad, infl] * acc[rad] - B[rad, infl] * vel[rad]``.
  For the symmetric potential-flow coefficients this equals the usual
  ``F = -A @ acc``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DOF_SUFFIXES = ("Surge", "Heave", "Pitch")


class HydroDatabaseError(ValueError):
    """A hydrodynamic database file is unusable; the message names the file and what is wrong."""


@dataclass
class HydroDatabase:
    """Linear hydrodynamic coefficients for ``n_bodies`` bodies with 3 planar DOFs each.

    Attributes
    ----------
    body_names : list[str]
        Body names, in DOF order.
    omega_rad_s : (n_omega,) float array
        Wave frequencies, strictly increasing, excluding 0 and infinity.
    added_mass : (n_omega, n_dof, n_dof) float array
        A(omega), indexed [omega, radiating_dof, influenced_dof].
    radiation_damping : (n_omega, n_dof, n_dof) float array
        B(omega), same indexing.
    added_mass_inf : (n_dof, n_dof) float array
        A at omega -> infinity (from an infinite-frequency solve).
    added_mass_zero : (n_dof, n_dof) float array or None
        A at omega -> 0 when the source provides it.
    froude_krylov : (n_omega, n_dir, n_dof) complex array
        Froude-Krylov excitation per metre of wave amplitude, e^{+i omega t}.
    diffraction : (n_omega, n_dir, n_dof) complex array
        Diffraction (scattering) excitation per metre of wave amplitude.
    wave_direction_rad : (n_dir,) float array
        Incident wave directions (0 = towards +x).
    hydrostatic_stiffness : (n_dof, n_dof) float array
        Linear hydrostatic restoring matrix about the body reference points.
    body_centre_m : (n_bodies, 3) float array
        Reference point (float centre) of each body in world coordinates, m.
    body_radius_m : (n_bodies,) float array
        Hemisphere radius used to mesh each body (geometry for viewers).
    rho_kg_m3, g_m_s2, water_depth_m : float
        Environment the coefficients were computed for (depth = inf allowed).
    source : str
        Where the data came from (file path and solver), for diagnostics.
    """

    body_names: list
    omega_rad_s: np.ndarray
    added_mass: np.ndarray
    radiation_damping: np.ndarray
    added_mass_inf: np.ndarray
    froude_krylov: np.ndarray
    diffraction: np.ndarray
    wave_direction_rad: np.ndarray
    hydrostatic_stiffness: np.ndarray
    body_centre_m: np.ndarray
    body_radius_m: np.ndarray
    rho_kg_m3: float = 1025.0
    g_m_s2: float = 9.81
    water_depth_m: float = float("inf")
    added_mass_zero: np.ndarray | None = None
    source: str = ""
    attrs: dict = field(default_factory=dict)

    @property
    def n_bodies(self) -> int:
        return len(self.body_names)

    @property
    def n_dof(self) -> int:
        return 3 * self.n_bodies

    @property
    def dof_names(self) -> list:
        return [f"{b}__{s}" for b in self.body_names for s in DOF_SUFFIXES]

    @property
    def excitation(self) -> np.ndarray:
        """Total linear excitation X = FK + diffraction, (n_omega, n_dir, n_dof), per m amplitude."""
        return self.froude_krylov + self.diffraction

    def excitation_at_direction(self, direction_rad: float = 0.0) -> np.ndarray:
        """Excitation (n_omega, n_dof) for one stored wave direction (no interpolation)."""
        idx = int(np.argmin(np.abs(np.angle(np.exp(1j * (self.wave_direction_rad - direction_rad))))))
        if abs(np.angle(np.exp(1j * (self.wave_direction_rad[idx] - direction_rad)))) > 1e-6:
            raise HydroDatabaseError(
                f"{self.source}: wave direction {direction_rad} rad not in database "
                f"(has {list(self.wave_direction_rad)})")
        return self.excitation[:, idx, :]

    def validate(self) -> "HydroDatabase":
        """Check shapes and finiteness; raise HydroDatabaseError naming the problem."""
        n, nd = len(self.omega_rad_s), self.n_dof
        checks = {
            "added_mass": (self.added_mass, (n, nd, nd)),
            "radiation_damping": (self.radiation_damping, (n, nd, nd)),
            "added_mass_inf": (self.added_mass_inf, (nd, nd)),
            "hydrostatic_stiffness": (self.hydrostatic_stiffness, (nd, nd)),
            "froude_krylov": (self.froude_krylov, (n, len(self.wave_direction_rad), nd)),
            "diffraction": (self.diffraction, (n, len(self.wave_direction_rad), nd)),
            "body_centre_m": (self.body_centre_m, (self.n_bodies, 3)),
        }
        for name, (arr, shape) in checks.items():
            arr = np.asarray(arr)
            if arr.shape != shape:
                raise HydroDatabaseError(f"{self.source}: '{name}' has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise HydroDatabaseError(f"{self.source}: '{name}' contains non-finite values")
        if n < 2 or np.any(np.diff(self.omega_rad_s) <= 0) or self.omega_rad_s[0] <= 0:
            raise HydroDatabaseError(f"{self.source}: 'omega' must be >= 2 strictly increasing positive values")
        return self
