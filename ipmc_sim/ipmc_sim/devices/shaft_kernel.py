"""The stepper motor's shaft over one sample, compiled (numba): its contacts with the strips'
tips and its sub-steps (semi-implicit Euler, Coulomb and viscous friction).

Written out of stepper_motor.Shaft because a push moves the shaft over hundreds of 1 ms
sub-steps per sample, each visiting every strip's pins: in Python that was most of a
sample. The geometry and the rules are Shaft's (its docstring); the arrays:

- free[j]: strip j's free tip along its path [m] (its lateral deflection less the rest
  offset), held over the sample; stiffness[j]: its force per metre against a pin [N/m];
- sides[j, m]: which side pin m of strip j's layer met the tip from (+1 ahead, -1 behind,
  0 not in the path), kept between samples and updated in place.
"""
import math

from numba import njit
import numpy as np


@njit(cache=True)
def _wrapped(angle):
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


@njit(cache=True)
def contacts(angle, free, stiffness, strip_angle, strip_layer, sides, geometry):
    """(each strip's push on its pins [N], the torque on the shaft [N m], the place [m] of
    the first pin each strip touches, NaN for none) with the shaft at `angle`.
    geometry = (pin radius R, half angle a, half chord h, start angle, layer offset, pin
    spacing)."""
    radius, half_angle, half_chord, start, layer_offset, spacing = (
        geometry[0], geometry[1], geometry[2], geometry[3], geometry[4], geometry[5])
    count = free.shape[0]
    pushes = np.zeros(count)
    touched = np.full(count, np.nan)
    torque = 0.0
    for j in range(count):
        remembered = False
        for m in range(4):
            remembered = remembered or sides[j, m] != 0
        if not remembered and abs(free[j]) >= half_chord:
            continue                             # the tip is off the circle: pins pass
        base = angle + start + strip_layer[j] * layer_offset - strip_angle[j]
        for m in range(4):
            psi = _wrapped(base + m * spacing)
            if abs(psi) >= half_angle:
                sides[j, m] = 0                  # not in the path (or has left it)
                continue
            place = radius * math.sin(psi)
            if sides[j, m] == 0:
                sides[j, m] = 1 if place > free[j] else -1
            if sides[j, m] * (free[j] - place) > 0.0:   # the free tip would be past it
                force = stiffness[j] * (free[j] - place)
                pushes[j] += force
                torque += force * radius * math.cos(psi)
                if math.isnan(touched[j]):
                    touched[j] = place
    return pushes, torque, touched


@njit(cache=True)
def advance(angle, rate, free, stiffness, strip_angle, strip_layer, sides, geometry,
            friction, steps, dt):
    """The shaft after `steps` sub-steps of dt [s]: (angle [rad], rate [rad/s], pushes at
    the end [N], whether a pin pushed into a strip at any sub-step). friction = (inertia
    [kg m^2], static torque [N m], dynamic torque [N m], damping [N m s])."""
    inertia, static_nm, dynamic_nm, damping = friction[0], friction[1], friction[2], friction[3]
    pushes, torque, _ = contacts(angle, free, stiffness, strip_angle, strip_layer, sides,
                                 geometry)
    clashed = False
    for j in range(pushes.shape[0]):
        clashed = clashed or pushes[j] < 0.0
    if rate == 0.0 and abs(torque) <= static_nm:
        return angle, rate, pushes, clashed     # at rest, held by friction: nothing moves
    for _ in range(steps):
        if rate == 0.0 and abs(torque) <= static_nm:
            break                                # stuck again
        direction = math.copysign(1.0, rate if rate != 0.0 else torque)
        net = torque - dynamic_nm * direction - damping * rate
        rate_next = rate + dt * net / inertia
        if rate != 0.0 and rate_next * rate < 0.0:
            rate_next = 0.0                      # friction stops it; it cannot reverse it
        angle += dt * rate_next
        rate = rate_next
        pushes, torque, _ = contacts(angle, free, stiffness, strip_angle, strip_layer, sides,
                                     geometry)
        for j in range(pushes.shape[0]):
            clashed = clashed or pushes[j] < 0.0
    return angle, rate, pushes, clashed
