"""A first-order-plus-dead-time strip: the yardstick of the chapter case (pure, no ROS).

Not a model of an IPMC. The chapter's 24 J say how its loops scored, not what its strip
was; fitted to them, a plant with one time constant and one delay says what shape of
response the data ask for (how fast, how much delay, how linear in the voltage), and
which of the 24 runs no plant of that shape reproduces. The IPMC variants of
`chapter_case` are judged against it (docs/chapter-case.md section 2c).

    y(s) = G exp(-d s) / (tau s + 1) v(s)

v is the driver's output (within +-driver_limit_v) through the rig's dead band; the
reading y(t_k - d) gets the laser's white noise, then its quantisation, as on the
simulated rig. The voltage is held between samples, so the response is exact at any
instant: from x_j = y(t_j) with v_j held, y(t_j + s) = a^(s / T) x_j + (1 - a^(s / T)) G v_j,
a = exp(-T / tau).
"""
import math
from typing import List

import numpy as np

from ipmc_common.settings import Setting, check_settings

from ..model.driver import dead_band
from ..model.sensor import LaserSensor
from ..rig import RIG_SETTINGS
from .device import ActuatorReading, DeviceSample, checked_voltages

# Its own settings; the others it reads are the simulated rig's, with their meaning there.
FIRST_ORDER_SETTINGS = {
    'gain_m_per_v': Setting(2e-3, 'static displacement per volt beyond the band [m/V]',
                            1e-6, 1.0),
    'time_constant_s': Setting(1.0, 'time constant tau of the response [s]', 1e-3, 1e3),
}
# The plants a study variant may name (`plant_model`): the IPMC of the simulated rig, or
# this yardstick.
PLANT_MODELS = ('ipmc', 'first_order_delay')
SHARED_SETTINGS = ('driver_limit_v', 'dead_band_v', 'sensor_delay_s', 'laser_noise_m',
                   'laser_resolution_m', 'seed', 'sample_rate_hz')


class FirstOrderDelayRig:
    """A Device of one actuator (devices/device.py), as ipmc_sim's SimulatedRig, so
    closed_loop.run_loop runs on it; `reset()` goes back to rest and draws the next noise
    stream of the seed. It has no circuit and no beam: the current and the tip angle read NaN."""

    actuator_count = 1

    def __init__(self, gain_m_per_v: float, time_constant_s: float, delay_s: float = 0.0,
                 dead_band_v: float = 0.0, driver_limit_v: float = 3.0,
                 laser_noise_m: float = 0.0, laser_resolution_m: float = 0.0, seed: int = 0,
                 sample_period_s: float = 0.1):
        self.gain_m_per_v = float(gain_m_per_v)
        self.time_constant_s = float(time_constant_s)
        self.delay_s = float(delay_s)
        self.dead_band_v = float(dead_band_v)
        self.driver_limit_v = float(driver_limit_v)
        self.sample_period_s = float(sample_period_s)
        self.sensor = LaserSensor(1.0, laser_resolution_m, laser_noise_m, seed)
        self._decay = math.exp(-self.sample_period_s / self.time_constant_s)
        # The reading lags by `whole` periods and a `part` of one more (0 <= part < 1).
        lag = self.delay_s / self.sample_period_s
        self._whole = int(math.floor(lag + 1e-12))
        self._part = lag - self._whole
        self.sequence = 0
        self.resets = -1
        self.reset()

    def reset(self):
        self.resets += 1
        self._rng = np.random.default_rng([self.sensor.seed, self.resets])
        # (y at t_j, voltage held from t_j) of the samples still in the delay, oldest first;
        # before the first, rest at 0 V.
        self._past: List[tuple] = [(0.0, 0.0)] * (self._whole + 2)
        self._output_v = 0.0
        self._sample = self._reading()

    @property
    def sample(self) -> DeviceSample:
        return self._sample

    def advance(self, voltages_v) -> DeviceSample:
        """Hold voltages_v[0] [V] over [t_k, t_k+1), then read at t_k+1."""
        (voltage_v,) = checked_voltages(voltages_v, self.actuator_count)
        output = min(max(float(voltage_v), -self.driver_limit_v), self.driver_limit_v)
        strip_v = float(dead_band(output, self.dead_band_v))
        y, _ = self._past[-1]
        self._past[-1] = (y, strip_v)
        y_next = self._decay * y + (1.0 - self._decay) * self.gain_m_per_v * strip_v
        self._past = self._past[1:] + [(y_next, 0.0)]
        self._output_v = output
        self.sequence += 1
        self._sample = self._reading()
        return self._sample

    def _reading(self) -> DeviceSample:
        # y(t_k - d): `whole` samples back, then `part` of a period into the interval
        # before, on which that interval's voltage was held.
        newest = len(self._past) - 1 - self._whole
        if self._part == 0.0:
            seen = self._past[newest][0]
        else:
            y, v = self._past[newest - 1]
            decay = self._decay ** (1.0 - self._part)
            seen = decay * y + (1.0 - decay) * self.gain_m_per_v * v
        reading = float(self.sensor.observe(np.array([seen]), self._rng)[0])
        strip = ActuatorReading(self._output_v, math.nan, reading, math.nan)
        return DeviceSample(self.sequence, self.sequence * self.sample_period_s, (strip,))


def first_order_rig_from_settings(settings: dict) -> FirstOrderDelayRig:
    """The rig of a plant_sim-like section: FIRST_ORDER_SETTINGS and SHARED_SETTINGS (the
    simulated rig's) checked against their ranges; any other key is ignored here."""
    own = check_settings(FIRST_ORDER_SETTINGS,
                         {k: v for k, v in settings.items() if k in FIRST_ORDER_SETTINGS},
                         'first_order_delay')
    shared = {k: RIG_SETTINGS[k].check(k, settings.get(k, RIG_SETTINGS[k].default))
              for k in SHARED_SETTINGS}
    return FirstOrderDelayRig(own['gain_m_per_v'], own['time_constant_s'],
                              shared['sensor_delay_s'], shared['dead_band_v'],
                              shared['driver_limit_v'], shared['laser_noise_m'],
                              shared['laser_resolution_m'], shared['seed'],
                              1.0 / shared['sample_rate_hz'])
