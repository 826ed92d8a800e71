"""The stepper motor's shaft over one sample, compiled (numba): its contacts with the strips'
tips and its sub-steps (semi-implicit Euler, Coulomb and viscous friction).

Written out of stepper_motor.Shaft because a push moves the shaft over hundreds of 1 ms
sub-steps per sample, each visiting every strip's pins: in Python that was most of a
sample. The geometry and the rules are Shaft's (its docstring); the arrays:

- free[j]: strip j's free tip along its path [m] (its lateral deflection less the rest
  offset), held over the sample; stiffness[j]: its force per metre against a pin [N/m];
- sides[j, m]: which side pin m of strip j's layer met the tip from (+1 ahead, -1 behind,
  0 not in the path), kept between samples and updated in place;
- beam = (nodes s, E I [N m^2], shape tolerance [m], force tolerance [m], iterations): the
  strips' (all alike) for the free tip and the force at an imposed tip (model/kernels.py);
- layout = (the tips' rest offset along their path [m], the path's distance from the axis
  [m], a strip's width round the shaft [rad]); pairs[p]: two strips of one layer.

`sample` is one sample of the device (stepper_motor.Shaft), `run` a whole program's
samples from precomputed moments (the design study): the same arithmetic.
"""
import math

from numba import njit
import numpy as np

from ..model import kernels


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


@njit(cache=True)
def _free_tip_y(moment, s, rigidity):
    """Beam.free_tip's y [m] for one moment [N m] (the chained segments in closed form)."""
    count = s.shape[0] - 1
    ds = s[1] - s[0]
    phi = moment * (ds / rigidity)
    chord = complex(ds, moment * (ds * ds / (2.0 * rigidity)))
    ratio = float(count) if phi == 0.0 else math.sin(0.5 * count * phi) / math.sin(0.5 * phi)
    tip = chord * np.exp(0.5j * (count - 1) * phi) * ratio
    return tip.imag


@njit(cache=True)
def _strips_touch(tips, strip_angle, pairs, path, width):
    """Whether two strips of one layer have their tips within a strip's width of each
    other round the shaft, either way."""
    for p in range(pairs.shape[0]):
        j, k = pairs[p, 0], pairs[p, 1]
        gap = ((strip_angle[k] + math.atan2(tips[k], path))
               - (strip_angle[j] + math.atan2(tips[j], path))) % (2.0 * math.pi)
        if min(gap, 2.0 * math.pi - gap) <= width:
            return True
    return False


@njit(cache=True)
def sample(angle, rate, moments, beam_s, beam_numbers, layout, strip_angle, strip_layer,
           sides, pairs, geometry, friction, steps, dt):
    """One sample with each strip's moment held [N m]: (angle, rate, pushes [N], clashed,
    collided, ok). The strips' stiffness against a pin: the secant from the free tip to
    the pin each touches as the sample starts (exact there), else 3 E I / L^3; ok is False
    when a beam solve did not converge. beam_numbers = (E I, L, shape tol, force tol,
    iterations)."""
    rigidity, length = beam_numbers[0], beam_numbers[1]
    rest_offset, path, width = layout[0], layout[1], layout[2]
    count = moments.shape[0]
    free = np.empty(count)
    for j in range(count):
        free[j] = _free_tip_y(moments[j], beam_s, rigidity) - rest_offset
    _, _, touched = contacts(angle, free, np.ones(count), strip_angle, strip_layer, sides,
                             geometry)
    stiffness = np.empty(count)
    ok = True
    for j in range(count):
        if math.isnan(touched[j]):
            stiffness[j] = 3.0 * rigidity / length ** 3
        else:
            hold = -kernels.tip_force_for_displacement(
                moments[j], touched[j] + rest_offset, beam_s, length, rigidity,
                beam_numbers[2], beam_numbers[3], int(beam_numbers[4]))
            ok = ok and math.isfinite(hold)
            stiffness[j] = hold / (free[j] - touched[j])
    angle, rate, pushes, clashed = advance(angle, rate, free, stiffness, strip_angle,
                                           strip_layer, sides, geometry, friction, steps, dt)
    tips = free - pushes / stiffness
    collided = _strips_touch(tips, strip_angle, pairs, path, width)
    return angle, rate, pushes, clashed, collided, ok


@njit(cache=True)
def run(moments, beam_s, beam_numbers, layout, strip_angle, strip_layer, pairs, geometry,
        friction, steps, dt):
    """The shaft from rest over moments[k, j] (strip j's at sample k+1): (angles [rad] at
    samples 0..n, samples with a clash, samples with a collision, ok)."""
    n, count = moments.shape
    sides = np.zeros((count, 4), dtype=np.int64)
    angles = np.zeros(n + 1)
    angle, rate, clashes, collisions, ok = 0.0, 0.0, 0, 0, True
    for k in range(n):
        angle, rate, _, clashed, collided, fine = sample(
            angle, rate, moments[k], beam_s, beam_numbers, layout, strip_angle, strip_layer,
            sides, pairs, geometry, friction, steps, dt)
        angles[k + 1] = angle
        clashes += clashed
        collisions += collided
        ok = ok and fine
    return angles, clashes, collisions, ok
