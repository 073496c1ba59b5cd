"""Naive references for the swarm's chaos measures: platoons by all pairs, the participation ratio.

Plain Python: every pair of robots looked at, components by breadth-first search, the
nearest image and the link test written as in MODEL.md's ring (x − L·floor(x/L + 1/2)).
"""

from __future__ import annotations

import math


def nearest_dx(dx, L):
    return dx - L * math.floor(dx / L + 0.5) if L > 0 else dx


def clusters(x, y, R, rho, L=0.0):
    """(count, labels): connected components of 'j within i's range or i within j's', lowest index as label."""
    n = len(x)
    adj = [[] for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            wx = nearest_dx(x[j] - x[i], L)
            wy = y[j] - y[i]
            lim = max(R[i] + rho[j], R[j] + rho[i])
            if wx * wx + wy * wy <= lim * lim:
                adj[i].append(j)
                adj[j].append(i)
    labels = [-1] * n
    count = 0
    for i in range(n):
        if labels[i] >= 0:
            continue
        count += 1
        labels[i] = i
        queue = [i]
        while queue:
            a = queue.pop()
            for b in adj[a]:
                if labels[b] < 0:
                    labels[b] = i
                    queue.append(b)
    return count, labels


def participation_ratio(sep):
    """1 / Σ w_i² with w_i = |sep_i|² / Σ_j |sep_j|² (rows of sep = robots); (0, weights 0) for a zero vector."""
    parts = [sum(c * c for c in row) for row in sep]
    total = sum(parts)
    if total == 0:
        return 0.0, [0.0] * len(parts)
    w = [p / total for p in parts]
    return 1.0 / sum(q * q for q in w), w
