"""The physics the chapter's model leaves out, each a model component with a few parameters,
and beside it the residual signature it predicts (what diagnose looks for, and what it
tells the user). Each one acts on the calibrated model's run of a recording (NominalRun)
and returns the channels it changes; the calibrated physics stays as it is.
"""
from dataclasses import dataclass
import math
from typing import Callable, Dict, Optional, Tuple

import numpy as np
from scipy.signal import lfilter

from ipmc_sim.model.driver import current_driven_input, dead_band
from ipmc_sim.model.dynamics import BeamMode
from ipmc_sim.model.electrolysis import faradaic_current
from ipmc_sim.model.kernels import second_order_filter

from .nominal import NominalRun


@dataclass(frozen=True)
class Augmentation:
    name: str
    description: str
    signature: str                       # the residual it predicts
    parameters: Tuple[str, ...]          # names, with units
    initial: Tuple[float, ...]
    low: Tuple[float, ...]
    high: Tuple[float, ...]
    channels: Tuple[str, ...]            # the channels it changes
    apply: Callable[[NominalRun, np.ndarray], Dict[str, np.ndarray]]
    # Parameters that are gains on the actuation, and the one of them that only rescales
    # what the coupling gain K already sets: free while Table 2.2 is held, held at 1 (the
    # others divided by it) when K is refitted with the augmentation.
    gains: Tuple[int, ...] = ()
    overall_gain: Optional[int] = None
    variant: str = ''                    # one of several forms of the same physics
    # A calibration can take up its effect (a loss with strain is, in steady steps, nearly
    # a loss with |V|, which the voltage-dependent K takes; a loss with operating time in
    # recordings made in order of rising voltage, too; a Faradaic current rising linearly
    # from its onset, which the steady-state coefficient a of a V^3 takes in large part,
    # moving the conductances and K with it): with the nominal model held it
    # scores little or nothing, so diagnose also calibrates it with Table 2.2 from the
    # initial parameters when no leader explains the residual. A dead band, too: the
    # calibration lowers the strip's conductances and K for its shortfall, and with them
    # held the band only adds to what they took (its held fit runs to a zero width). A
    # driver's output resistance as well: the strip's series resistance and conductances
    # take its sag (on a 4.85 ohm driver its held fit ran to 3.5 milliohm).
    absorbed: bool = False
    # The channel it always changes, when it has one (a band at the driver changes the
    # current first): where the nominal residual there is noise, it is not calibrated again.
    shows_first_in: Optional[str] = None
    # False where the calibration takes the effect whole, so that with the nominal model
    # held its fit always runs to no effect at all (a dead band: to zero width, in null
    # cases and in cases of it alike): it is then only scored at its initial values there,
    # for the ranking, and found by the second round (absorbed).
    held_fit: bool = True
    # Whether a recording can show it at all (None: every recording that has one of its
    # channels); diagnose does not fit it where none can.
    shows_in: Optional[Callable[[object], bool]] = None
    # Parameters of the model file's entry that physics sets and this form does not fit.
    fixed: Tuple[Tuple[str, float], ...] = ()

    @property
    def key(self) -> str:
        return f'{self.name}/{self.variant}' if self.variant else self.name

    def parameters_of(self, values) -> Dict[str, float]:
        """The model file's parameters: the fitted `values`, and the fixed ones."""
        return {**dict(self.fixed), **dict(zip(self.parameters, map(float, values)))}


def _dehydration(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # Solvent loss lowers the ionic transport that bends the strip: the stress the current
    # induces falls with operating time at a rate r that fades over tau,
    # g(t) = g0 - r tau (1 - exp(-t / tau)): a strip drying to a floor (tau short) and one
    # losing gain steadily (tau long against the recordings: g0 - r t) are both in it.
    rate, tau, g0 = p
    gain = g0 - rate * tau * -np.expm1(-run.operating_time_s / tau)
    return run.channels_from_stress(run.result.stress_pa * gain)


def _drying_polymer(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The same loss of solvent seen in the polymer as a whole: the ions' mobility and the
    # double layers' capacitance fall with the water, so the current the strip draws falls
    # too, by a share s of the actuation's loss (s = 0: the actuation alone, s = 1: the
    # current as much), over the whole strip (the clamped part dries as well).
    rate, tau, g0, share = p
    gain = g0 - rate * tau * -np.expm1(-run.operating_time_s / tau)
    out = run.channels_from_stress(run.result.stress_pa * gain)
    if 'current_a' in run.model.channels:
        out['current_a'] = (run.current_a * (1.0 - share * (1.0 - gain / g0)))[run.index]
    return out


def _asymmetry(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # Electrodes that differ: the same current bends the strip more one way than the other;
    # the coupling input carries a gain g+ under positive and g- under negative voltage
    # (both free: the calibration has already averaged them into K).
    factor = np.where(run.runs.voltage >= 0, p[0], p[1])
    return run.channels_from_stress(run.stress_for_input_factor(factor))


def _bend_asymmetry(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The same physics seen from the strip: the electrode on one face gives less, so the
    # stress that bends toward that face is smaller, sigma (g+ if sigma > 0 else g-).
    stress = run.result.stress_pa
    return run.channels_from_stress(np.where(stress >= 0, p[0], p[1]) * stress)


def _surface_strain(run: NominalRun) -> np.ndarray:
    """|eps| = |sigma| / E: the surface strain the induced stress asks for (at t/2 from the
    middle, of the curvature M / EI)."""
    return np.abs(run.result.stress_pa) / run.params.youngs_modulus_pa


def _electrode_strain_of(run: NominalRun, blocked_ratio: float) -> np.ndarray:
    """The strain the electrodes see: |sigma| / E on a free strip; on a blocked one that
    times a ratio of its own. A stop takes the bending away (the curvature it leaves runs
    from -M / 2EI at the clamp to M / EI at the tip for a point stop at the tip), and how
    much of the free strip's strain the electrodes keep depends on where they crack and on
    how the stop holds the strip, which the quasi-static model does not say."""
    strain = _surface_strain(run)
    return strain * blocked_ratio if run.model.recording.info.condition == 'blocked' else strain


def _through_the_electrodes(run: NominalRun, factor: np.ndarray,
                            current_share: float) -> Dict[str, np.ndarray]:
    """The channels when the free section's electrodes pass `factor` (per grid sample) of
    the current that bends the strip: the stress scaled by it, and the beam section's
    current lowered by the share s of that loss, times 1 - s (1 - factor) (s = 1: the
    current falls as the stress does; s = 0: the current finds its way round the cracks,
    through the other face or the uncracked film, and only the actuation is lost); the
    clamped section's current (its electrodes under the clamp do not bend) as it was."""
    out = run.channels_from_stress(run.result.stress_pa * factor)
    if 'current_a' in run.model.channels:
        before = run.model.recording.info.current_sampled == 'before_switch'
        beam = (run.result.current_beam_before_switch_a if before
                else run.result.current_beam_a)
        out['current_a'] = (run.current_a - beam * current_share * (1.0 - factor))[run.index]
    return out


def _electrode_strain(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # Platinum electrodes crack as the strip bends: their sheet resistance rises with the
    # surface strain, less of the current reaches the strip's far part, and the stress
    # falls. Resistance rising in proportion to the strain, R (1 + beta |eps|), passes a
    # current (so a stress) divided by the same factor: the beam section's current falls
    # with it, and the current at the driver too.
    return _through_the_electrodes(run, 1.0 / (1.0 + p[0] * _electrode_strain_of(run, p[1])),
                                   p[2])


def _electrode_cracks(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The same physics when each increment of strain opens cracks across a fixed share of
    # the conducting paths left (a film breaking up): the current and the stress times
    # exp(-beta |eps|).
    return _through_the_electrodes(run, np.exp(-p[0] * _electrode_strain_of(run, p[1])), p[2])


# The equilibrium voltage of water splitting at 25 C [V]: where a Tafel overpotential counts
# from (the chapter's strips work in de-ionized water).
WATER_SPLITTING_V = 1.23


def _with_faradaic(run: NominalRun, extra: np.ndarray) -> Dict[str, np.ndarray]:
    # It follows the voltage at once: read before the switch, a sample shows the current of
    # the voltage held before it.
    if run.model.recording.info.current_sampled == 'before_switch':
        extra = np.concatenate([[0.0], extra[:-1]])
    return {'current_a': run.current_a[run.index] + extra[run.index]}


def _electrolysis(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # Faradaic current of water splitting, which bends nothing: a branch across the strip
    # that conducts once |V| exceeds its decomposition voltage (1.23 V plus the electrodes'
    # overpotential), through its own resistance: G_F sign(V) max(|V| - V_d, 0).
    conductance, onset = p
    return _with_faradaic(run, faradaic_current(run.voltage_v, conductance, onset))


def _tafel_electrolysis(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The same branch with the reaction's kinetics in it (model/electrolysis.py): from the
    # equilibrium voltage on, exponential in the overpotential while the current is small
    # (Tafel slope b, exchange current i0), linear once the resistance takes most of it.
    # The overpotential at which a current shows is set by i0 and b: a free onset as well
    # would trade off against i0 exactly wherever the current is above i0.
    conductance, slope, exchange = p
    return _with_faradaic(run, faradaic_current(run.voltage_v, conductance, WATER_SPLITTING_V,
                                                slope, exchange))


def current_driven_voltage_of(run: NominalRun, limit_a: float = math.inf,
                              resistance_ohm: float = 0.0):
    """(voltage [V] held on the grid, its simulation) of a driver whose output depends on
    its current (a limit limit_a [A], an output resistance resistance_ohm [ohm];
    model/driver.py), where the recording logged only the command."""
    voltage = current_driven_input(run.plant, run.voltage_v, run.model.sample_period_s,
                                   limit_a, resistance_ohm, np.flatnonzero(run.command_only))
    if np.array_equal(voltage, run.voltage_v):
        return voltage, run.result
    return voltage, run.plant.simulate(voltage, run.model.sample_period_s)


def _current_limit(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # A driver that limits its current: at the current peaks (after a voltage step, at a
    # fast sine's extremes) the voltage it holds sags below the command. Where the voltage
    # at the strip was logged, the input already has the sag: nothing to add.
    limit = p[0]
    if not run.command_only.any() or np.max(np.abs(run.electrical.current_a[run.command_only])) \
            <= limit:
        return {}
    return run.channels_of(current_driven_voltage_of(run, limit_a=limit)[1])


def _output_resistance(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # A driver with an output resistance (a sense resistor, an amplifier's output stage,
    # the leads): the strip sees the command less R times its current, so most after a
    # step, while its capacitances charge; the current falls with it, and the response
    # lags. As the limit's, seen only where the voltage at the strip was not logged.
    if not run.command_only.any():
        return {}
    return run.channels_of(current_driven_voltage_of(run, resistance_ohm=p[0])[1])


def _dead_band(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # A dead band between the driver and the strip (a driver stage with a threshold, an
    # overpotential at the clamp contacts): the strip sees 0 V while |V| <= w and |V| - w
    # beyond, the knee rounded over about +-k (a real threshold is rarely sharp: a diode's
    # or an electrode reaction's onset), and every channel follows from the circuit on.
    voltage = dead_band(run.voltage_v, p[0], p[1])
    return run.channels_of(run.plant.simulate(voltage, run.model.sample_period_s))


def logs_command_only(model) -> bool:
    """True when some sample of the recording (before its last, which a live bag may not
    have closed) has the command and not the voltage at the strip."""
    return bool(np.any(~np.isfinite(model.recording.voltage_v[:-1])))


def _beam_inertia(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The strip's first bending mode in its medium: y'' + 2 z w y' + w^2 y = w^2 y_qs.
    frequency, damping = p
    if 'displacement_m' not in run.model.channels:
        return {}
    quasi_static = run.channels_from_stress(run.result.stress_pa)['displacement_m']
    h = run.model.sample_period_s
    phi, g0, g1 = BeamMode(frequency, damping).discretise(h)
    # x_k+1 = Phi x_k + g0 u_k + g1 u_k+1, y = x[0]: a second-order filter of u.
    a = np.array([1.0, -np.trace(phi), np.linalg.det(phi)])
    b = _beam_numerator(phi, g0, g1)
    y0 = quasi_static[0]
    out = second_order_filter(b, a, quasi_static - y0) + y0
    return {'displacement_m': out}


def _beam_numerator(phi, g0, g1):
    """Numerator of y/u = c (zI - Phi)^-1 (g0 + g1 z), c = (1, 0), over det(zI - Phi) =
    z^2 - tr(Phi) z + det(Phi), in powers z^0 .. z^-2. For a 2x2 matrix adj(zI - Phi) =
    z I + M with M = Phi - tr(Phi) I."""
    m = phi - np.trace(phi) * np.eye(2)
    # c (z I + M)(g0 + g1 z) = z^2 c g1 + z (c g0 + c M g1) + c M g0
    return np.array([g1[0], g0[0] + (m @ g1)[0], (m @ g0)[0]])


def _sensor_delay(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The reading at t is the displacement at t - d: linear between samples.
    d = p[0]
    if 'displacement_m' not in run.model.channels:
        return {}
    y = run.channels_from_stress(run.result.stress_pa)['displacement_m']
    t = run.time_s[run.index]
    return {'displacement_m': np.interp(t - d, t, y, left=y[0])}


def _sensor_lag(run: NominalRun, p) -> Dict[str, np.ndarray]:
    # The reading follows the displacement with a time constant tau, sample by sample as
    # the rig's reading path filters (model/dynamics.py ReadingPath): y_k = a y_k-1 +
    # (1 - a) x_k, a = exp(-h / tau), from rest at the first value.
    if 'displacement_m' not in run.model.channels:
        return {}
    x = run.channels_from_stress(run.result.stress_pa)['displacement_m']
    a = math.exp(-run.model.sample_period_s / p[0])
    y, _ = lfilter([1.0 - a], [1.0, -a], x, zi=[a * x[0]])
    return {'displacement_m': y}


# The sensitivity beta to the strain, and the share of a free strip's strain a blocked
# one's electrodes see (1: as much).
STRAIN_PARAMETERS = ('strain_sensitivity', 'blocked_strain_ratio', 'current_share')
STRAIN_SIGNATURE = ('displacement and force residual against the response, growing faster '
                    'than its size and the same both ways (largest at the largest '
                    'deflection, whatever the voltage that made it); the current a little '
                    'lower at large deflection (the free section\'s share of it)')

ELECTROLYSIS_SIGNATURE = ('current residual of the sign of V, only above a decomposition '
                          'voltage of 1.23 V or more, following the voltage at once '
                          '(displacement and force unaffected), growing with |V|')

LIBRARY = {a.key: a for a in (
    Augmentation('dehydration_drift',
                 'actuation gain falling with operating time (solvent loss, in air)',
                 'displacement and force residual of the sign of the response, growing in '
                 'magnitude with operating time; current unaffected',
                 ('rate_per_s', 'time_constant_s', 'gain_at_start'), (1e-4, 3600.0, 1.0),
                 (1e-9, 10.0, 0.2), (0.1, 1e6, 5.0),
                 ('displacement_m', 'force_n'), _dehydration, gains=(0, 2),
                 overall_gain=2, absorbed=True),
    Augmentation('dehydration_drift',
                 'the polymer losing solvent with operating time (in air): actuation and '
                 'current both falling, the current by a share of the actuation\'s loss',
                 'displacement and force residual of the sign of the response, growing in '
                 'magnitude with operating time; the current falling with them',
                 ('rate_per_s', 'time_constant_s', 'gain_at_start', 'current_share'),
                 (1e-4, 3600.0, 1.0, 0.5), (1e-9, 10.0, 0.2, 0.0), (0.1, 1e6, 5.0, 2.0),
                 ('displacement_m', 'force_n', 'current_a'), _drying_polymer, gains=(0, 2),
                 overall_gain=2, absorbed=True, variant='through the polymer'),
    Augmentation('direction_asymmetry',
                 'different actuation gain for positive and negative voltage (the two '
                 'electrodes differ)',
                 'displacement and force residual proportional to the response, of one sign '
                 'under positive voltage and the other under negative; current unaffected',
                 ('gain_positive', 'gain_negative'), (1.0, 1.0), (0.1, 0.1), (10.0, 10.0),
                 ('displacement_m', 'force_n'), _asymmetry, gains=(0, 1),
                 overall_gain=0, variant='by voltage sign'),
    Augmentation('direction_asymmetry',
                 'different actuation gain for bending one way and the other (the two '
                 'electrodes differ)',
                 'displacement and force residual proportional to the response, of one sign '
                 'while the strip bends one way and the other sign the other way; current '
                 'unaffected',
                 ('gain_positive', 'gain_negative'), (1.0, 1.0), (0.1, 0.1), (10.0, 10.0),
                 ('displacement_m', 'force_n'), _bend_asymmetry, gains=(0, 1),
                 overall_gain=0, variant='by bending direction'),
    Augmentation('electrode_resistance_strain',
                 'electrode resistance rising with curvature (cracking platinum), so less '
                 'actuation at large deflection',
                 STRAIN_SIGNATURE, STRAIN_PARAMETERS, (30.0, 1.0, 0.5), (1e-2, 0.1, 0.0),
                 (1e5, 3.0, 1.0),
                 ('displacement_m', 'force_n', 'current_a'), _electrode_strain,
                 variant='resistance in proportion to strain', absorbed=True),
    Augmentation('electrode_resistance_strain',
                 'electrode resistance rising with curvature (cracks opening across the '
                 'platinum film), so less actuation at large deflection',
                 STRAIN_SIGNATURE, STRAIN_PARAMETERS, (30.0, 1.0, 0.5), (1e-2, 0.1, 0.0),
                 (1e5, 3.0, 1.0),
                 ('displacement_m', 'force_n', 'current_a'), _electrode_cracks,
                 variant='paths lost exponentially with strain', absorbed=True),
    Augmentation('electrolysis_current',
                 'extra Faradaic current above about 1.23 V (water splitting) that makes no '
                 'bending',
                 ELECTROLYSIS_SIGNATURE + ', linearly',
                 ('conductance_s', 'decomposition_voltage_v'), (1e-3, 1.5), (1e-7, 1.0),
                 (10.0, 2.9),
                 ('current_a',), _electrolysis, variant='linear above its onset',
                 absorbed=True, shows_first_in='current_a'),
    Augmentation('electrolysis_current',
                 "extra Faradaic current from water's equilibrium voltage (1.23 V) on "
                 "(water splitting) that makes no bending, limited by the reaction's "
                 "kinetics at first and by the branch's resistance once large",
                 ELECTROLYSIS_SIGNATURE + ', exponentially at first (a decade per few tenths '
                 'of a volt), then linearly',
                 ('conductance_s', 'tafel_slope_v', 'exchange_current_a'), (1e-2, 0.1, 1e-5),
                 (1e-7, 1e-3, 1e-12), (10.0, 1.0, 1.0),
                 ('current_a',), _tafel_electrolysis,
                 variant='Tafel kinetics behind a resistance', absorbed=True,
                 shows_first_in='current_a',
                 fixed=(('decomposition_voltage_v', WATER_SPLITTING_V),)),
    Augmentation('beam_inertia',
                 "the strip's first bending mode in its medium (mass, added mass, damping), "
                 'which the quasi-static beam lacks',
                 'displacement residual at every fast change of the response (lag, then '
                 'overshoot and ringing), correlated with the input at short lags; current '
                 'and blocked force unaffected',
                 ('frequency_hz', 'damping_ratio'), (5.0, 0.3), (0.05, 0.02), (1e3, 5.0),
                 ('displacement_m',), _beam_inertia),
    Augmentation('sensor_delay',
                 'a transport delay in the displacement measurement',
                 'displacement residual proportional to the response\'s rate of change, the '
                 'residual-input cross-correlation peaking at the lag of the delay',
                 ('delay_s',), (0.01,), (0.0,), (2.0,),
                 ('displacement_m',), _sensor_delay, variant='transport delay'),
    Augmentation('sensor_delay',
                 'a first-order lag in the displacement measurement (the sensor\'s own time '
                 'constant, an averaging filter in its electronics)',
                 'displacement residual after every fast change of the response, of the '
                 'sign of the change and decaying with one time constant (no overshoot), '
                 'the residual-input cross-correlation largest at short lags',
                 ('lag_s',), (0.02,), (1e-4,), (5.0,),
                 ('displacement_m',), _sensor_lag, variant='first-order lag',
                 fixed=(('delay_s', 0.0),)),
    Augmentation('driver_current_limit',
                 'a driver that limits its current, so the voltage at the strip sags at the '
                 'current peaks (seen only where that voltage was not logged)',
                 "current residual at the current peaks only: the recorded current flat at "
                 "one level wherever the model's rises beyond it (after voltage steps, at "
                 "the extremes of a fast sine), of the sign of the model's current; the "
                 'displacement and force lag there; only in recordings that logged the '
                 'command and not the voltage at the strip',
                 ('current_limit_a',), (1.0,), (1e-4,), (100.0,),
                 ('current_a', 'displacement_m', 'force_n'), _current_limit,
                 shows_in=logs_command_only, variant='hard limit',
                 fixed=(('output_resistance_ohm', 0.0),)),
    Augmentation('driver_current_limit',
                 'a driver with an output resistance (a sense resistor, an amplifier\'s '
                 'output stage), so the voltage at the strip falls by its resistance times '
                 'the current (seen only where that voltage was not logged)',
                 "current residual after every voltage step, of the sign of the model's "
                 'current and in proportion to it (the model\'s current peaks cut by a '
                 'share, not to one level), decaying as the strip charges; the displacement '
                 'and force lag there; only in recordings that logged the command and not the '
                 'voltage at the strip',
                 ('output_resistance_ohm',), (1.0,), (1e-3,), (1e4,),
                 ('current_a', 'displacement_m', 'force_n'), _output_resistance,
                 shows_in=logs_command_only, variant='output resistance',
                 fixed=(('current_limit_a', 1e3),), absorbed=True,
                 shows_first_in='current_a'),
    Augmentation('driver_dead_band',
                 'a dead band between the driver and the strip (a driver stage with a '
                 'threshold, an overpotential at the clamp contacts): 0 V at the strip while '
                 '|V| is within it, |V| less its width beyond, the knee between rounded '
                 'over about +-knee_v',
                 'current, displacement and force all short of the model by the same voltage: '
                 'nothing within +-w of 0 V (a sine\'s response flat about each zero '
                 'crossing, the current there only the strip\'s discharge), the response of '
                 '|V| - w beyond it, a shortfall relatively larger at small |V| (1 V steps '
                 'lose more than 3 V ones); in closed loop, the voltage the controller '
                 'needed larger by about w; a rounded knee leaves the response between '
                 'w - k and w + k neither zero nor |V| - w',
                 ('width_v', 'knee_v'), (0.1, 0.02), (1e-3, 0.0), (2.0, 1.0),
                 ('current_a', 'displacement_m', 'force_n'), _dead_band, absorbed=True,
                 shows_first_in='current_a', held_fit=False),
)}

# In the library's list, not yet in code: mechanism_friction (needs the stepper and joint).
PLANNED = ('mechanism_friction',)
