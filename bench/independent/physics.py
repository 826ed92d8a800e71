"""The strip's electrical and electromechanical physics, integrated sample by sample: our
own realisation of the chapter's section 2.2.1-2.2.2 with the effects acting inside it.

State (Python floats, for speed in a scalar loop):
    x = [v_cf, v_cs, v_bf, v_bs, sigma_s, sigma_f, T]
the capacitor voltages of the clamped (c) and free-beam (b) sections' fast and slow RC
branches [V], the two modal parts of the induced stress [Pa] and the strip's temperature
rise [K] (only with self-heating).

Each section: a steady resistor G_ss V || (R_f + C_f) || (R_s + C_s) across its polymer
voltage; the free section is fed through the electrodes' resistance R_e (eq. 2.1). The
elements are evaluated at the strip's present |V| (Table 2.2's laws), the capacitor
voltages carried across a change of V. The coupling C_EM(s) = K (s + Z) / (s^2 + P1 s + P2)
is carried in modal form, d sigma_i / dt = m_i sigma_i + A_i u with u the free section's
ionic current per unit free length: each part keeps its value when V changes and relaxes
at its new rate (docs/model-note.md argues why; a stress that jumped at a voltage switch
would not be physical).

Integration: classical Runge-Kutta, several sub-steps per held sample (the step below 0.3
of the fastest rate), the algebraic parts (the free section's node voltage with a
Faradaic branch, a driver's or a diode's voltage) solved at every stage. So a state- or
time-dependent element (an electrode resistance that rises with curvature, a sagging
driver) reaches every channel the physics reaches: the current, the stress, the bending.
"""
import math

from .effects import CoreHooks
from .material import Strip, steady_conductivity_s_per_m

STATE_SIZE = 7
V_BRACKET = 3.45          # |V| the root finders search within [V] (laws stay positive)


def _illinois(f, lo: float, hi: float, f_lo: float, f_hi: float, tol: float = 1e-11):
    """Root of an increasing f on [lo, hi] with f(lo) <= 0 <= f(hi) (regula falsi with the
    Illinois modification: bracketed, superlinear)."""
    side = 0
    x = hi
    for _ in range(80):
        span = f_hi - f_lo
        x = 0.5 * (lo + hi) if span <= 0 else (lo * f_hi - hi * f_lo) / span
        fx = f(x)
        if fx == 0.0 or hi - lo < tol:
            return x
        if fx > 0:
            hi, f_hi = x, fx
            if side > 0:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = x, fx
            if side < 0:
                f_hi *= 0.5
            side = -1
        if abs(fx) < 1e-13:
            return x
    return x


def _root_near(f, guess: float, step: float = 0.01):
    """Root of an increasing f near `guess`: a bracket grown from it (the last solution
    is a few millivolts off, so it is found in one or two tries), then Illinois."""
    guess = min(max(guess, -V_BRACKET), V_BRACKET)
    f0 = f(guess)
    if f0 == 0.0:
        return guess
    direction = 1.0 if f0 < 0 else -1.0
    a, fa = guess, f0
    while True:
        b = min(max(guess + direction * step, -V_BRACKET), V_BRACKET)
        fb = f(b)
        if (fb >= 0) == (direction > 0) or b in (-V_BRACKET, V_BRACKET):
            break
        a, fa = b, fb
        step *= 4.0
    lo, hi, f_lo, f_hi = (a, b, fa, fb) if direction > 0 else (b, a, fb, fa)
    return _illinois(f, lo, hi, f_lo, f_hi)


class StripPhysics:
    """The ODE of one strip with its core effects, for one condition (free or blocked)."""

    def __init__(self, strip: Strip, hooks: CoreHooks, blocked: bool = False):
        self.strip, self.hooks, self.blocked = strip, hooks, blocked
        m = strip.material
        self.m = m
        self.g_c = strip.shape_factor_m(strip.length_clamped_m)
        self.g_b = strip.shape_factor_m(strip.length_beam_m)
        self.area_c = strip.length_clamped_m * strip.width_m
        self.area_b = strip.length_beam_m * strip.width_m
        self.r_e0 = strip.electrode_resistance_ohm
        self.l_b = strip.length_beam_m
        self.t = strip.thickness_m
        self.moment_per_stress = 2.0 * strip.second_moment_m4 / strip.thickness_m   # EIM
        self.e0 = m.youngs_pa
        self._law_v = self._mode_v = None
        self._law = self._mode = None
        self._guess = {'resistance': 0.0, 'limit': 0.0, 'diode': 0.0}

    # -------------------------------------------------------------- element values
    def laws(self, v_abs: float):
        """The circuit's Table 2.2 laws at |V|: (rho_f, rho_s, eps_f, eps_s, 1/rho_ss)."""
        if v_abs == self._law_v:
            return self._law
        m = self.m
        law = (m.rho_f_ohm_m.at(v_abs), m.rho_s_ohm_m.at(v_abs), m.eps_f_f_per_m.at(v_abs),
               m.eps_s_f_per_m.at(v_abs), steady_conductivity_s_per_m(m, v_abs))
        self._law_v, self._law = v_abs, law
        return law

    def modes(self, v_abs: float):
        """C_EM at |V| in modal form: (m_s, m_f, A_s, A_f), the poles (slow first) and
        residues of K (s + Z) / (s^2 + P1 s + P2)."""
        if v_abs == self._mode_v:
            return self._mode
        m = self.m
        k, z = m.k_gain.at(v_abs), m.z_per_s.at(v_abs)
        p1, p2 = m.p1_per_s.at(v_abs), m.p2_per_s2.at(v_abs)
        root = math.sqrt(0.25 * p1 * p1 - p2)
        m_s, m_f = -0.5 * p1 + root, -0.5 * p1 - root
        mode = (m_s, m_f, k * (m_s + z) / (m_s - m_f), k * (m_f + z) / (m_f - m_s))
        self._mode_v, self._mode = v_abs, mode
        return mode

    def fastest_rate_per_s(self) -> float:
        """The fastest rate of the ODE over 0-3 V [1/s], for the sub-step."""
        rate = 0.0
        for v in (0.0, 1.5, 3.0):
            rho_f, _, eps_f, _, _ = self.laws(v)
            rate = max(rate, 1.0 / (rho_f * eps_f), -self.modes(v)[1])
        return rate

    def moment_nm(self, x) -> float:
        """The electrically induced moment EIM = 2 sigma I / t [N m] of a state."""
        sigma = x[4] + x[5]
        a = self.hooks.asymmetry
        if a is not None and a.form == 'swelling_side' and sigma * a.weak_sign > 0:
            sigma *= 1.0 - a.delta
        return self.moment_per_stress * sigma

    # -------------------------------------------------------------- the circuit
    def _circuit(self, vs: float, x, fc: float, fcap: float, r_series: float):
        """Currents at strip voltage vs: (total [A], ionic free-section current [A],
        d v_cf, d v_cs, d v_bf, d v_bs [V/s])."""
        h = self.hooks
        va = abs(vs)
        rho_f, rho_s, eps_f, eps_s, y_ss = self.laws(va)
        cap_c = cap_b = fcap
        if h.asymmetry is not None and h.asymmetry.form == 'interface_area':
            a = h.asymmetry
            cap_c *= 1.0 - a.delta_cap * a.polarity_weight(x[0] + x[1])
            cap_b *= 1.0 - a.delta_cap * a.polarity_weight(x[2] + x[3])
        # clamped section, straight across the strip's voltage
        g = self.g_c * fc
        i_cf = g / rho_f * (vs - x[0])
        i_cs = g / rho_s * (vs - x[1])
        i_c = i_cf + i_cs + g * y_ss * vs
        far = h.faradaic
        if far is not None:
            i_c += far.current(vs, self.area_c)[0]
        # free section, through R_e: node equation at its polymer voltage vb
        g = self.g_b * fc
        gf, gs, gss = g / rho_f, g / rho_s, g * y_ss
        gr = 1.0 / r_series
        den = gr + gss + gf + gs
        rhs = vs * gr + gf * x[2] + gs * x[3]
        vb = rhs / den
        i_bf_far = 0.0
        if far is not None:
            for _ in range(30):
                i_bf_far, di = far.current(vb, self.area_b)
                res = den * vb + i_bf_far - rhs
                step = res / (den + di)
                vb -= step
                if abs(step) < 1e-13:
                    break
            i_bf_far = far.current(vb, self.area_b)[0]
        i_bf = gf * (vb - x[2])
        i_bs = gs * (vb - x[3])
        i_b = (vs - vb) * gr
        total = i_c + i_b
        if h.leak_ohm is not None:
            total += vs / h.leak_ohm
        c_c, c_b = self.g_c * cap_c, self.g_b * cap_b
        return (total, i_b - i_bf_far, i_cf / (c_c * eps_f), i_cs / (c_c * eps_s),
                i_bf / (c_b * eps_f), i_bs / (c_b * eps_s))

    # -------------------------------------------------------------- one evaluation
    def evaluate(self, t_s: float, x, v_cmd: float):
        """Derivatives and outputs at session time t [s], state x, command v_cmd [V]:
        (dx, current [A], driver output [V], strip voltage [V])."""
        h = self.hooks
        fc = fcap = fk = fe = 1.0
        if h.hydration is not None:
            fc, fcap, fk, fe = h.hydration.factors(t_s)
        if h.heating is not None:
            fc *= 1.0 + h.heating.alpha_per_k * x[6]
        r_series = self.r_e0
        if h.cracking is not None:
            kappa = self.moment_nm(x) / (self.e0 * fe * self.strip.second_moment_m4)
            r_series *= h.cracking.resistance_factor(kappa, self.t, self.blocked)

        def circuit(vs):
            return self._circuit(vs, x, fc, fcap, r_series)

        v_out = v_cmd
        if h.driver is not None:
            vs, out = self._driven(v_cmd, circuit)
            v_out = vs
        elif h.dead_band is not None:
            if h.dead_band.form == 'diode':
                vs, out = self._through_diodes(v_cmd, circuit)
            else:
                vs = h.dead_band.strip_voltage(v_cmd)
                out = circuit(vs)
        else:
            vs = v_cmd
            out = circuit(vs)
        total, ionic = out[0], out[1]
        m_s, m_f, a_s, a_f = self.modes(abs(vs))
        u = ionic / self.l_b * fk
        a = h.asymmetry
        if a is not None and a.form in ('cathode_gain', 'interface_area'):
            u *= 1.0 - a.delta * a.polarity_weight(x[2] + x[3])
        d_temp = 0.0
        if h.heating is not None:
            d_temp = (vs * total - x[6] / h.heating.r_th_k_per_w) / h.heating.c_th_j_per_k
        dx = (out[2], out[3], out[4], out[5], m_s * x[4] + a_s * u, m_f * x[5] + a_f * u,
              d_temp)
        return dx, total, v_out, vs

    def _driven(self, v_cmd: float, circuit):
        """The strip voltage of a current-limited / resistive driver, and the circuit there."""
        d = self.hooks.driver
        if d.output_ohm > 0:
            r = d.output_ohm

            def f(v):
                return v + r * circuit(v)[0] - v_cmd
            vs = _root_near(f, self._guess['resistance'])
            self._guess['resistance'] = vs
        else:
            vs = v_cmd
        out = circuit(vs)
        if math.isfinite(d.limit_a) and abs(out[0]) > d.limit_a:
            target = math.copysign(d.limit_a, out[0])

            def g(v):
                return circuit(v)[0] - target
            vs = _root_near(g, self._guess['limit'])
            self._guess['limit'] = vs
            out = circuit(vs)
        return vs, out

    def _through_diodes(self, v_out: float, circuit):
        """The strip voltage behind an antiparallel diode pair: v_out - vs = drop(I(vs))."""
        band = self.hooks.dead_band

        def f(v):
            return v + band.drop_v(circuit(v)[0]) - v_out
        vs = _root_near(f, self._guess['diode'])
        self._guess['diode'] = vs
        return vs, circuit(vs)

    # -------------------------------------------------------------- a held series
    def run(self, command_v, sample_period_s: float, x0, t0_s: float, substeps: int,
            record: bool = True):
        """Integrate over a held command series. Returns a dict: 'x_end', and with
        `record`: per sample 'current_after_a' (just after the switch to V[k]),
        'current_before_a' (just before it, V[k-1] still held), 'driver_v', 'strip_v'
        (at t_k after the switch), and on the sub-step grid 'fine_t_s' (session time)
        and 'fine_moment_nm' (EIM), n * substeps + 1 points."""
        h = sample_period_s
        dt = h / substeps
        x = list(x0)
        ev = self.evaluate
        n = len(command_v)
        cur_after, cur_before, v_drv, v_str = [], [], [], []
        fine_t, fine_m = [], []
        prev_v = 0.0
        for k in range(n):
            v = float(command_v[k])
            tk = t0_s + k * h
            for j in range(substeps):
                t = tk + j * dt
                k1, total, vo, vs = ev(t, x, v)
                if record:
                    fine_t.append(t)
                    fine_m.append(self.moment_nm(x))
                    if j == 0:
                        cur_after.append(total)
                        v_drv.append(vo)
                        v_str.append(vs)
                        if v != prev_v:
                            cur_before.append(ev(t, x, prev_v)[1])
                        else:
                            cur_before.append(total)
                half = 0.5 * dt
                x2 = [a + half * b for a, b in zip(x, k1)]
                k2 = ev(t + half, x2, v)[0]
                x3 = [a + half * b for a, b in zip(x, k2)]
                k3 = ev(t + half, x3, v)[0]
                x4 = [a + dt * b for a, b in zip(x, k3)]
                k4 = ev(t + dt, x4, v)[0]
                sixth = dt / 6.0
                x = [a + sixth * (b + 2.0 * c + 2.0 * d + e)
                     for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
            prev_v = v
        out = {'x_end': x}
        if record:
            fine_t.append(t0_s + n * h)
            fine_m.append(self.moment_nm(x))
            out.update(current_after_a=cur_after, current_before_a=cur_before,
                       driver_v=v_drv, strip_v=v_str, fine_t_s=fine_t, fine_moment_nm=fine_m)
        return out

    def substeps_for(self, sample_period_s: float, extra_rate_per_s: float = 0.0) -> int:
        """Sub-steps per sample: the step below 0.3 of the fastest rate (and below 5 ms
        where a driver or diode is solved along the way, so the sag is followed)."""
        rate = max(self.fastest_rate_per_s(), extra_rate_per_s)
        dt_max = 0.3 / rate
        if self.hooks.driver is not None or self.hooks.dead_band is not None:
            dt_max = min(dt_max, 5e-3)
        return max(1, math.ceil(sample_period_s / dt_max - 1e-9))
