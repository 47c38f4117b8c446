"""Flow matching as π0 trains and samples it (the noise-at-t=1 convention of LeRobot's π0).

    x_t = t·ε + (1 − t)·a,   target velocity u = ε − a,   t ~ Beta(α, β)·(1 − t_min) + t_min
    sampling: x_1 = ε ~ N(0, I), then n Euler steps x_{t−Δ} = x_t − Δ·v(x_t, t) down to t = 0.

Beta(1.5, 1) puts more mass near t = 1 (high noise), where the velocity is hardest to predict; t_min keeps t away
from 0, where x_t is the data itself and the target degenerates.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor


def sample_time(n: int, alpha: float, beta: float, time_min: float, device=None) -> Tensor:
    """(n,) flow times in (time_min, 1], drawn from torch's global RNG (saved with every training checkpoint)."""
    if n < 1:
        raise ValueError(f"sample_time needs n >= 1, got {n}")
    draw = torch.distributions.Beta(torch.tensor(float(alpha)), torch.tensor(float(beta))).sample((n,))
    return (draw * (1.0 - time_min) + time_min).to(device)


def interpolate(actions: Tensor, noise: Tensor, t: Tensor) -> tuple[Tensor, Tensor]:
    """(x_t, target velocity ε − a). actions, noise: (B, k, A); t: (B,)."""
    tt = t.to(actions.dtype)[:, None, None]
    return tt * noise + (1.0 - tt) * actions, noise - actions


def euler(velocity: Callable[[Tensor, Tensor], Tensor], noise: Tensor, num_steps: int) -> Tensor:
    """Integrate dx/dt = velocity(x, t) from x(1) = noise to t = 0 in `num_steps` equal Euler steps."""
    if num_steps < 1:
        raise ValueError(f"euler needs num_steps >= 1, got {num_steps}")
    x = noise
    dt = 1.0 / num_steps
    for i in range(num_steps):
        t = torch.full((x.shape[0],), 1.0 - i * dt, dtype=x.dtype, device=x.device)
        x = x - dt * velocity(x, t)
    return x


__all__ = ["euler", "interpolate", "sample_time"]
