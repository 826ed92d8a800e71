"""Electromechanical coupling (chapter section 2.2.2, eqs. 2.13-2.14).

    sigma(s) = C_EM(s) u(s),   C_EM(s) = K (s + Z) / (s^2 + P1 s + P2)

The chapter does not say what u is beyond "I(x)", the current at a point along the beam.
Here u is the beam-section current per unit length of beam, I_B / L_B [A/m], uniform along
the free section because the circuit lumps it into one branch set. Why this reading (and not
the current in amperes, or per unit area) is in docs/model-note.md: it is the only one that
gives the millimetre displacements and gram-force blocked forces the chapter's samples show.
`coupling_input` is the one place that fixes it.

Realisation: controllable canonical form, states q = [q1, q2] with dq1/dt = q2,
dq2/dt = -P2 q1 - P1 q2 + u, sigma = K (Z q1 + q2). When the voltage, and so K, Z, P1, P2,
change between samples, q is continuous and sigma follows the new coefficients.
"""
import numpy as np

from . import lti
from .geometry import Geometry
from .parameters import MaterialParameters
from .segments import ExponentialSegments


def coupling_input(beam_current: ExponentialSegments, geometry: Geometry) -> ExponentialSegments:
    """u = I_B / L_B [A/m]: the beam current spread evenly over the free length."""
    return beam_current.scaled(1.0 / geometry.length_beam_m)


class Coupling:
    """C_EM with voltage-dependent K, Z, P1, P2 (Table 2.2)."""

    def __init__(self, params: MaterialParameters):
        self.params = params

    def coefficients(self, voltage_abs: np.ndarray):
        p = self.params
        return (p.coupling_gain_k(voltage_abs), p.coupling_zero_z_per_s(voltage_abs),
                p.coupling_p1_per_s(voltage_abs), p.coupling_p2_per_s2(voltage_abs))

    def respond(self, voltage: np.ndarray, u: ExponentialSegments, h: float,
                q0: np.ndarray):
        """Exact response to u (exponential sums per sample) with coefficients set by V.

        Returns (states (2, n + 1), stress (n,) [Pa] at the start of every sample).
        """
        levels, inverse = np.unique(np.abs(voltage), return_inverse=True)
        K, Z, P1, P2 = self.coefficients(levels)
        A = np.zeros((2, 2, levels.size))
        A[0, 1] = 1.0
        A[1, 0] = -P2
        A[1, 1] = -P1
        mu = lti.eigenvalues_2x2(A, 'coupling C_EM')
        P = lti.spectral_projectors(A, mu)
        Phi = lti.transition(P, mu, h)
        K, Z, mu, P, Phi = (q[..., inverse] for q in (K, Z, mu, P, Phi))
        # Forced part: sum_i P_i b * integral of exp(mu_i (h - s)) u(s) ds, b = [0, 1].
        weight = lti.exp_convolution(mu, np.zeros_like(mu), h) * u.constant
        for j in range(u.rate.shape[0]):
            weight += u.amplitude[j] * lti.exp_convolution(mu, u.rate[j], h)
        forced = weight[0] * P[0, :, 1] + weight[1] * P[1, :, 1]
        states = lti.affine_scan(Phi, forced, q0)
        q = states[:, :-1]
        stress = K * (Z * q[0] + q[1])
        return states, stress
