"""A linear test plant with the device interface (sample / advance with one voltage per
actuator, ipmc_sim/devices/device.py), for the IFT tests."""
from dataclasses import dataclass


@dataclass
class Reading:
    displacement_m: float


class LinearRig:
    """y_k+1 = a y_k + b u_k: a first-order lag with a one-sample delay, noise-free, linear
    (the case where IFT's gradient is exact). b in m/V."""

    def __init__(self, a=0.8, b=2e-4):
        self.a, self.b = a, b
        self.reset()

    def reset(self):
        self.y = 0.0

    @property
    def sample(self):
        return Reading(self.y)

    def advance(self, voltages_v):
        (u,) = voltages_v
        self.y = self.a * self.y + self.b * u
        return Reading(self.y)
