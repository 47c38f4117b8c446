"""Flow matching (models/pi/flow.py): the time distribution, the interpolation path and the Euler sampler."""

from __future__ import annotations

import pytest
import torch

from models.pi.flow import euler, interpolate, sample_time


def test_sample_time_is_a_scaled_beta_in_range():
    """20000 draws of Beta(1.5, 1)·0.999 + 0.001: mean 0.6004 (SE ~0.002), P(t > 0.5) = 1 - 0.5**1.5 ~ 0.646."""
    torch.manual_seed(0)
    t = sample_time(20_000, 1.5, 1.0, 0.001)
    assert t.shape == (20_000,) and t.dtype == torch.float32
    assert (t > 0.001).all() and (t <= 1.0).all()
    assert t.mean().item() == pytest.approx(0.6 * 0.999 + 0.001, abs=0.01)
    assert (t > 0.5).float().mean().item() == pytest.approx(1 - 0.5**1.5, abs=0.015)
    # Another shape: Beta(1, 1) is uniform, scaled into (0.2, 1].
    u = sample_time(20_000, 1.0, 1.0, 0.2)
    assert (u > 0.2).all() and u.mean().item() == pytest.approx(0.6, abs=0.01)


def test_sample_time_follows_the_global_seed_and_rejects_empty():
    torch.manual_seed(3)
    a = sample_time(16, 1.5, 1.0, 0.001)
    torch.manual_seed(3)
    assert torch.equal(a, sample_time(16, 1.5, 1.0, 0.001))
    with pytest.raises(ValueError, match="n >= 1"):
        sample_time(0, 1.5, 1.0, 0.001)


def test_interpolate_runs_from_actions_at_zero_to_noise_at_one():
    torch.manual_seed(0)
    actions, noise = torch.randn(3, 5, 2), torch.randn(3, 5, 2)
    x_t, target = interpolate(actions, noise, torch.tensor([1.0, 0.0, 0.25]))
    torch.testing.assert_close(x_t[0], noise[0])
    torch.testing.assert_close(x_t[1], actions[1])
    torch.testing.assert_close(x_t[2], 0.25 * noise[2] + 0.75 * actions[2])
    torch.testing.assert_close(target, noise - actions)
    # The path is straight: its time derivative is the target velocity.
    x_hi, _ = interpolate(actions, noise, torch.full((3,), 0.7))
    x_lo, _ = interpolate(actions, noise, torch.full((3,), 0.3))
    torch.testing.assert_close((x_hi - x_lo) / 0.4, target)


@pytest.mark.parametrize("num_steps", [1, 3, 10])
def test_euler_integrates_the_straight_path_exactly(num_steps):
    """velocity = ε − a (the flow-matching target of a known a) takes x(1) = ε to x(0) = a for any step count."""
    torch.manual_seed(0)
    a, noise = torch.randn(2, 4, 3), torch.randn(2, 4, 3)
    times = []

    def velocity(x, t):
        times.append(t.clone())
        return noise - a

    torch.testing.assert_close(euler(velocity, noise, num_steps), a)
    assert len(times) == num_steps
    assert all(t.shape == (2,) for t in times)
    expected = [1.0 - i / num_steps for i in range(num_steps)]
    assert [t[0].item() for t in times] == pytest.approx(expected)


def test_euler_steps_on_the_current_state():
    """dx/dt = x: each step multiplies by (1 − 1/n), so x(0) = (1 − 1/n)**n · x(1)."""
    x1 = torch.tensor([[[2.0, -1.0]]])
    torch.testing.assert_close(euler(lambda x, t: x, x1, 4), x1 * (1 - 1 / 4) ** 4)


def test_euler_rejects_zero_steps():
    with pytest.raises(ValueError, match="num_steps >= 1"):
        euler(lambda x, t: x, torch.zeros(1, 2, 3), 0)
