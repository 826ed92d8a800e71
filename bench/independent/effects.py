"""The effects, as the physics meets them: each one a small object the strip simulation asks
at the place where the effect acts (physics.py, mechanics.py, sensor.py). The forms and
parametrisations are this bench's own; every one is written out in README.md.

An effect specification is a plain mapping {'effect', 'realisation', 'parameters'} (what
truth.json records); `hooks_of(spec)` turns it into the hooks below.
"""
from dataclasses import dataclass, field
import math
from typing import Optional

# ---------------------------------------------------------------- inside the circuit


@dataclass(frozen=True)
class Hydration:
    """Solvent left in a strip drying in air, h(t) in (0, 1], t the wall time since the
    session's first sample [s] (evaporation goes on between recordings too).

    linear:      h = max(floor, 1 - rate t)
    exponential: h = exp(-t / tau)              (drying toward nothing)
    saturating:  h = floor + (1 - floor) exp(-t / tau)   (drying to an equilibrium content)

    What the water content changes, each a power of h: the ionic conductances (1 / rho_f,
    1 / rho_s, the steady one) h^cond, the double-layer capacitances h^cap, the coupling
    gain K h^gain (less water to move), the modulus E h^-stiff (a dry membrane is stiffer)."""

    form: str
    rate_per_s: float = 0.0
    tau_s: float = 1.0
    floor: float = 0.0
    exp_cond: float = 1.5
    exp_cap: float = 0.5
    exp_gain: float = 1.0
    exp_stiff: float = 0.5

    def h(self, t_s: float) -> float:
        if self.form == 'constant':       # (held at floor: for calibrating a severity)
            return self.floor
        if self.form == 'linear':
            return max(self.floor, 1.0 - self.rate_per_s * t_s, 1e-3)
        if self.form == 'exponential':
            return max(math.exp(-t_s / self.tau_s), 1e-3)
        return self.floor + (1.0 - self.floor) * math.exp(-t_s / self.tau_s)

    def factors(self, t_s: float):
        """(conductance, capacitance, coupling gain, modulus) factors at t."""
        h = self.h(t_s)
        return (h ** self.exp_cond, h ** self.exp_cap, h ** self.exp_gain,
                h ** -self.exp_stiff)


# 8-point Gauss-Legendre on [0, 1]: the electrode's resistance summed along the free length.
_GL = ((0.0198550717512319, 0.0506142681451881), (0.1016667612931866, 0.1111905172266872),
       (0.2372337950418355, 0.1568533229389436), (0.4082826787521751, 0.1813418916891810),
       (0.5917173212478249, 0.1813418916891810), (0.7627662049581645, 0.1568533229389436),
       (0.8983332387068134, 0.1111905172266872), (0.9801449282487681, 0.0506142681451881))


@dataclass(frozen=True)
class Cracking:
    """Platinum electrode cracking open under tension: the sheet resistance of a face at a
    point grows with the surface strain there (or with the curvature),

    measure 'strain':    e = kappa t / 2 (tension on that face),  x = e / ref
    measure 'curvature': x = kappa / ref [ref in 1/m]
    law 'linear':      r = 1 + c x
    law 'power':       r = 1 + c x^p
    law 'exponential': r = exp(c x)

    faces 'tension': only the face in tension cracks open (the compressed one closes its
    cracks, r = 1); 'both': both faces by |x| (cracks from drying, opening either way).
    The resistance of a face is the mean of r along the free length (the curvature of a
    blocked strip changes sign along it), R_e = R_S L_B / w (r_top + r_bottom) / 2."""

    measure: str
    law: str
    coefficient: float
    reference: float
    power: float = 2.0
    faces: str = 'tension'

    def ratio(self, x: float) -> float:
        if x <= 0.0:
            return 1.0
        if self.law == 'linear':
            return 1.0 + self.coefficient * x
        if self.law == 'power':
            return 1.0 + self.coefficient * x ** self.power
        return math.exp(min(self.coefficient * x, 50.0))

    def resistance_factor(self, curvature_tip_per_m: float, thickness_m: float,
                          blocked: bool) -> float:
        """R_e / R_e0 for a curvature at the tip (free: uniform along the strip; blocked on a
        stop at the tip, small deflection: kappa(s) = kappa_tip (1 - 1.5 (1 - s / L)))."""
        scale = thickness_m / 2.0 if self.measure == 'strain' else 1.0
        if not blocked:
            points = ((1.0, 1.0),)
        else:
            points = tuple((1.0 - 1.5 * (1.0 - s), w) for s, w in _GL)
        top = bottom = 0.0
        for shape, weight in points:
            x = curvature_tip_per_m * shape * scale / self.reference
            if self.faces == 'both':
                r = self.ratio(abs(x))
                top += weight * r
                bottom += weight * r
            else:
                top += weight * self.ratio(x)
                bottom += weight * self.ratio(-x)
        return 0.5 * (top + bottom)


@dataclass(frozen=True)
class Faradaic:
    """Water splitting at the electrodes above an onset: a current through the polymer's
    surface that carries no cations through it, so it makes no bending. Per unit electrode
    area, at the local polymer voltage |v| (V across the clamped part, V_B on the free part,
    whose Faradaic share flows through the electrodes' resistance too):

    linear:        j = g (|v| - onset)+
    tafel:         j = j0 (exp((|v| - onset) / b) - 1)+
    tafel_series:  j = j0 (exp((|v| - onset - j A R) / b) - 1)+   (the gas-film / solution
                   resistance R of the whole strip's area A in series, solved per point)
    Returns (current [A], d current / d v [S]) for an area [m^2]."""

    form: str
    onset_v: float
    coefficient: float          # g [S/m^2] or j0 [A/m^2]
    slope_v: float = 0.1        # b
    series_ohm_m2: float = 0.0  # R A (an area-specific resistance) [ohm m^2]

    def current(self, v: float, area_m2: float):
        a = abs(v)
        s = 1.0 if v >= 0 else -1.0
        over = a - self.onset_v
        if over <= 0.0:
            return 0.0, 0.0
        if self.form == 'linear':
            return s * self.coefficient * over * area_m2, self.coefficient * area_m2
        j0, b = self.coefficient, self.slope_v
        if self.form == 'tafel':
            e = math.exp(min(over / b, 60.0))
            return s * j0 * (e - 1.0) * area_m2, j0 * e / b * area_m2
        r = self.series_ohm_m2
        # Solve f(j) = j - j0 (exp((over - j r) / b) - 1) = 0 by Newton from the smaller of
        # the two asymptotes (both above the root): f is increasing and concave, so after
        # the first step the iterates climb to the root from below.
        j = min(j0 * (math.exp(min(over / b, 60.0)) - 1.0), over / r)
        for _ in range(40):
            e = j0 * math.exp(min((over - j * r) / b, 60.0))
            f = j - (e - j0)
            df = 1.0 + e * r / b
            step = f / df
            j -= step
            if abs(step) < 1e-12 * (1.0 + abs(j)):
                break
        j = max(j, 0.0)
        e = j0 * math.exp(min((over - j * r) / b, 60.0))
        dj = (e / b) / (1.0 + e * r / b)
        return s * j * area_m2, dj * area_m2


@dataclass(frozen=True)
class Asymmetry:
    """The two electrodes differ; bending toward `weak_sign` (+1 or -1) is weaker.

    cathode_gain:   the swelling (coupling input) is (1 - delta) times as large while the
                    weak electrode is the cathode, i.e. while the free part's stored charge
                    has the weak sign (a smooth switch over +-0.02 V of capacitor voltage)
    swelling_side:  the induced stress is (1 - delta) times as large on the weak side
                    (the expanding layer under the weak electrode is thinner / softer)
    interface_area: the weak electrode's interface is smaller: as cathode_gain, and its
                    double-layer capacitances (1 - delta_cap) times as large, so the current
                    differs too"""

    form: str
    delta: float
    weak_sign: float = -1.0
    delta_cap: float = 0.0

    def polarity_weight(self, capacitor_v: float) -> float:
        """0 when the stored charge has the strong sign, 1 the weak, smooth between."""
        z = self.weak_sign * capacitor_v / 0.02
        if z > 30:
            return 1.0
        if z < -30:
            return 0.0
        return 1.0 / (1.0 + math.exp(-z))


@dataclass(frozen=True)
class Driver:
    """A driver that cannot source its command's current:

    hard:             the voltage at the strip is the command while |I| <= limit, else the
                      voltage at which |I| = limit (a current-compliance limit, solved
                      continuously while the strip charges)
    resistance:       V_strip = V_cmd - R_out I (an output / sense resistance)
    hard_resistance:  both, the limit after the resistance"""

    form: str
    limit_a: float = math.inf
    output_ohm: float = 0.0


@dataclass(frozen=True)
class DeadBand:
    """A threshold between the driver's output and the strip:

    hard:  V_strip = sign(V) max(|V| - w, 0)
    tanh:  V_strip = sign(V) (|V| - w tanh(|V| / w))   (cubic near 0, |V| - w far out)
    diode: an antiparallel diode pair in the lead, V_out - V_strip = sign(I) n ln(1 + |I| /
           I_s) with n [V] the diode's n V_T; w is its drop at `reference_a`"""

    form: str
    width_v: float
    diode_n_v: float = 0.06
    reference_a: float = 1e-3

    @property
    def saturation_a(self) -> float:
        return self.reference_a / math.expm1(self.width_v / self.diode_n_v)

    def strip_voltage(self, v_out: float) -> float:
        a, s = abs(v_out), (1.0 if v_out >= 0 else -1.0)
        if self.form == 'hard':
            return s * max(a - self.width_v, 0.0)
        return s * (a - self.width_v * math.tanh(a / self.width_v))

    def drop_v(self, current_a: float) -> float:
        s = 1.0 if current_a >= 0 else -1.0
        return s * self.diode_n_v * math.log1p(abs(current_a) / self.saturation_a)


@dataclass(frozen=True)
class Heating:
    """Beyond the library: Joule self-heating, C_th dT/dt = V I - T / R_th, the ionic
    conductances (1 + alpha T) times larger (T the rise above the bath) [K]."""

    r_th_k_per_w: float
    c_th_j_per_k: float
    alpha_per_k: float


@dataclass
class CoreHooks:
    """What acts inside the electrical and coupling physics (physics.py)."""

    hydration: Optional[Hydration] = None
    cracking: Optional[Cracking] = None
    faradaic: Optional[Faradaic] = None
    asymmetry: Optional[Asymmetry] = None
    driver: Optional[Driver] = None
    dead_band: Optional[DeadBand] = None
    heating: Optional[Heating] = None
    leak_ohm: Optional[float] = None   # beyond the library: a leakage path at the clamp

# ---------------------------------------------------------------- mechanics and sensor


@dataclass(frozen=True)
class BeamMode:
    """The strip's first bending mode (with the fluid's added mass), which the quasi-static
    beam leaves out:

    single:  the curvature follows the quasi-static one through
             q'' + 2 zeta w q' + w^2 q = w^2 q_static
    two:     the first two clamped-free Euler-Bernoulli modes (w2 = 6.267 w1) on top of the
             quasi-static shape, each its own oscillator, zeta2 = zeta sqrt(w1 / w2)
    drag:    single, with the fluid's quadratic (Morison) drag added:
             q'' + 2 zeta w q' + c_d |q'| q' / q_ref + w^2 (q - q_static) = 0
    On a stop at the tip (blocked) the clamped-pinned mode (4.39 w1) rings on the force."""

    form: str
    omega_rad_per_s: float
    zeta: float
    drag: float = 0.0


@dataclass(frozen=True)
class StressRelaxation:
    """Beyond the library: the polymer's stress relaxes under a stop (viscoelastic): the
    moment holding a blocked strip is M - c LP_tau[M] (a standard linear solid; a free strip,
    unloaded, is not affected)."""

    fraction: float
    tau_s: float


@dataclass(frozen=True)
class SensorPath:
    """What lies between the displacement at the spot and the laser's output:

    transport:  a delay of d seconds
    lag:        a first-order lag, tau y' = x - y
    average:    the mean over the last T seconds (the sensor's averaging setting)
    Beyond the library: zero creep (offset A (1 - exp(-t / tau)) + r t of the session's
    wall time t) and play in the mount (a backlash band +-b)."""

    delay_s: float = 0.0
    lag_s: float = 0.0
    average_s: float = 0.0
    creep_amplitude_m: float = 0.0
    creep_tau_s: float = 1.0
    creep_rate_m_per_s: float = 0.0
    play_m: float = 0.0


@dataclass
class Hooks:
    core: CoreHooks = field(default_factory=CoreHooks)
    mode: Optional[BeamMode] = None
    relaxation: Optional[StressRelaxation] = None
    sensor: Optional[SensorPath] = None


def hooks_of(spec: Optional[dict]) -> Hooks:
    """The hooks of one effect specification {'effect', 'realisation', 'parameters'}."""
    hooks = Hooks()
    if not spec or spec.get('effect', 'none') in ('none', None):
        return hooks
    effect, p = spec['effect'], dict(spec.get('parameters', {}))
    kind = p.pop('kind', effect)
    if kind == 'dehydration_drift':
        hooks.core.hydration = Hydration(**p)
    elif kind == 'electrode_resistance_strain':
        hooks.core.cracking = Cracking(**p)
    elif kind == 'electrolysis_current':
        hooks.core.faradaic = Faradaic(**p)
    elif kind == 'direction_asymmetry':
        hooks.core.asymmetry = Asymmetry(**p)
    elif kind == 'driver_current_limit':
        hooks.core.driver = Driver(**p)
    elif kind == 'driver_dead_band':
        hooks.core.dead_band = DeadBand(**p)
    elif kind == 'beam_inertia':
        hooks.mode = BeamMode(**p)
    elif kind == 'sensor_delay':
        hooks.sensor = SensorPath(**p)
    elif kind == 'joule_heating':
        hooks.core.heating = Heating(**p)
    elif kind == 'clamp_leakage':
        hooks.core.leak_ohm = float(p['leak_ohm'])
    elif kind == 'stress_relaxation':
        hooks.relaxation = StressRelaxation(**p)
    elif kind in ('laser_zero_creep', 'laser_mount_play'):
        hooks.sensor = SensorPath(**p)
    else:
        raise ValueError(f'unknown effect kind {kind!r}')
    return hooks
