"""Naive references for the controller path: sensors with imperfections, the noise generator, RK4 with memory.

Plain Python: integers masked to 64 bits for the hash, tuples for states, the exact
reading from tests/naive.py, and the semantics of docs/controllers.md written out step
by step (readings taken at grid states, undelayed sensors re-read at every stage with
the step's noise, delayed ones held, ``update`` after each step).
"""

from __future__ import annotations

import math

from naive import sense

MASK = (1 << 64) - 1


def mix(z):
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def hash_key(seed, run, step, sensor, stream):
    h = mix((seed + 0x9E3779B97F4A7C15) & MASK)
    h = mix(h ^ run)
    h = mix(h ^ step)
    return mix(h ^ (sensor * 4 + stream))


def uniform(seed, run, step, sensor, stream):
    return (hash_key(seed, run, step, sensor, stream) >> 11) / 2.0 ** 53


def normal(seed, run, step, sensor):
    u1 = ((hash_key(seed, run, step, sensor, 0) >> 11) + 1) / 2.0 ** 53
    u2 = (hash_key(seed, run, step, sensor, 1) >> 11) / 2.0 ** 53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def reading(wall, sensor, x, y, theta, phi, R, seed, run, step):
    """One sensor's reading (before delay) at a pose, with step ``step``'s random numbers."""
    R_i = sensor.R if sensor.R is not None else R
    phi_i = sensor.phi if sensor.phi is not None else phi
    if sensor.dropout > 0 and uniform(seed, run, step, sensor_index(sensor), 2) < sensor.dropout:
        return R_i
    d = sense(wall, x, y, theta + sensor.mount, phi_i, R_i)
    if sensor.noise > 0:
        d = min(max(d + sensor.noise * normal(seed, run, step, sensor_index(sensor)), 0.0), R_i)
    if sensor.quantum > 0:
        d = min(sensor.quantum * math.floor(d / sensor.quantum + 0.5), R_i)
    return d


_INDEX = {}


def sensor_index(sensor):
    return _INDEX[id(sensor)]


def trajectory(wall, law, update, s0, steps, *, sensors, phi, v, alpha, R, r, dt, params=(), seed=0, run=0):
    """States s_0 … s_steps of a controlled robot; ``law(t, s, readings, p) -> (ω, ds_memory, speed)``.

    ``p`` is a dict with v, alpha, R, r, phi, dt and the controller's parameters;
    ``update(t, s, readings, p) -> s`` returns the state after the discrete update.
    """
    for i, sen in enumerate(sensors):
        _INDEX[id(sen)] = i
    p = dict(v=v, alpha=alpha, R=R, r=r, phi=phi, dt=dt, **dict(params))
    taken = []  # taken[n] = readings at s_n (before delay)

    def take(state, n):
        return [reading(wall, sen, state[0], state[1], state[2], phi, R, seed, run, n) for sen in sensors]

    def seen(n, fresh=None):
        out = []
        for i, sen in enumerate(sensors):
            if sen.delay == 0:
                out.append(taken[n][i] if fresh is None else fresh[i])
            else:
                out.append(taken[max(n - sen.delay, 0)][i])
        return out

    def deriv(t, state, rd):
        om, dmem, speed = law(t, state, rd, p)
        return (speed * math.cos(state[2]), speed * math.sin(state[2]), om) + tuple(dmem)

    state = tuple(s0)
    taken.append(take(state, 0))
    states = [state]
    for n in range(steps):
        t0 = n * dt
        k1 = deriv(t0, state, seen(n))
        st = tuple(a + 0.5 * dt * b for a, b in zip(state, k1))
        k2 = deriv(t0 + 0.5 * dt, st, seen(n, take(st, n)))
        st = tuple(a + 0.5 * dt * b for a, b in zip(state, k2))
        k3 = deriv(t0 + 0.5 * dt, st, seen(n, take(st, n)))
        st = tuple(a + dt * b for a, b in zip(state, k3))
        k4 = deriv((n + 1) * dt, st, seen(n, take(st, n)))
        state = tuple(a + dt / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(state, k1, k2, k3, k4))
        taken.append(take(state, n + 1))
        if update is not None:
            state = tuple(update((n + 1) * dt, state, seen(n + 1), p))
        states.append(state)
    return states
