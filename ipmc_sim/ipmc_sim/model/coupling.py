"""Electromechanical coupling (chapter section 2.2.2, eqs. 2.13-2.14).

    sigma(s) = C_EM(s) u(s),   C_EM(s) = K (s + Z) / (s^2 + P1 s + P2)

The chapter does not say what u is beyond "I(x)", the current at a point along the beam.
Here u is the beam-section current per unit length of beam, I_B / L_B [A/m], uniform along
the free section because the circuit lumps it into one branch set. Why this reading (and not
the current in amperes, or per unit area) is in docs/model-note.md: it is the only one that
gives the millimetre displacements and gram-force blocked forces the chapter's samples show.
`coupling_input` is the one place that fixes it.

Realisation: modal form, the stress as the sum of its fast and its slow part,
    sigma = sigma_f + sigma_s,   dsigma_i/dt = m_i sigma_i + A_i u,
m_f < m_s < 0 the roots of s^2 + P1 s + P2 and A_i = K (m_i + Z) / (m_i - m_j) the residues
of C_EM. With K, Z, P1, P2 held this is C_EM exactly, so a step from rest is what the
chapter identified. When the voltage, and so the coefficients, change, each part keeps its
value and relaxes from there at its new rate toward its new level: the voltage sets how
fast stress builds and relaxes, not the stress present (the water has already moved through
the polymer), so displacement and force never jump (docs/model-note.md, section 6).
"""
import numpy as np

from ipmc_common.geometry import Geometry

from . import kernels
from .errors import ModelError
from .parameters import MaterialParameters
from .runs import Runs
from .segments import ExponentialSegments


def coupling_input(beam_current: ExponentialSegments, geometry: Geometry) -> ExponentialSegments:
    """u = I_B / L_B [A/m]: the beam current spread evenly over the free length."""
    return beam_current.scaled(1.0 / geometry.length_beam_m)


def modal(K, Z, P1, P2):
    """((m_s, m_f), (A_s, A_f)) of K (s + Z) / (s^2 + P1 s + P2), for arrays or floats."""
    half, disc = -0.5 * P1, 0.25 * P1 * P1 - P2
    if np.any(disc <= 1e-18 * P1 * P1):
        raise ModelError('coupling C_EM: poles not real and distinct (P1^2 <= 4 P2)')
    root = disc ** 0.5
    m_s, m_f = half + root, half - root
    return (m_s, m_f), (K * (m_s + Z) / (m_s - m_f), K * (m_f + Z) / (m_f - m_s))


class Coupling:
    """C_EM with voltage-dependent K, Z, P1, P2 (Table 2.2), run `time_scale` a times faster:
    C_EM(s / a) = K a (s + Z a) / (s^2 + P1 a s + P2 a^2), whose step response at t is
    C_EM's at a t, with the same static gain K Z / P2 (MaterialParameters.
    coupling_time_scale; a = 1: the chapter's)."""

    def __init__(self, params: MaterialParameters, time_scale: float = 1.0):
        self.params = params
        self.time_scale = float(time_scale)

    def coefficients(self, voltage_abs: np.ndarray):
        p, a = self.params, self.time_scale
        return (p.coupling_gain_k(voltage_abs) * a, p.coupling_zero_z_per_s(voltage_abs) * a,
                p.coupling_p1_per_s(voltage_abs) * a, p.coupling_p2_per_s2(voltage_abs) * a * a)

    def modes(self, voltage_abs):
        """Poles of C_EM, the slow one first (m_s > m_f), and their residues
        [Pa s^-1 per (A/m)]: C_EM(s) = sum_i A_i / (s - m_i). Arrays or floats alike."""
        return modal(*self.coefficients(voltage_abs))

    def respond(self, runs: Runs, u: ExponentialSegments, q0: np.ndarray):
        """Exact response to u (one exponential sum per run) with coefficients set by V.

        Returns (states (2, n + 1), stress (n,) [Pa] at every sample).
        """
        mu, residues = (np.stack(q) for q in self.modes(runs.levels_v))
        # Over one sample from s: q_i -> exp(m_i h) q_i + A_i (the integral over it of
        # exp(m_i (h - t)) u(s + t)), u = c + sum_j a_j exp(r_j s) exp(r_j t).
        states = kernels.coupling_response(
            mu, residues, u.constant, u.amplitude, u.rate, runs.length, runs.level_of_run,
            runs.sample_period_s, np.asarray(q0, dtype=float))
        return states, states[0, :-1] + states[1, :-1]
