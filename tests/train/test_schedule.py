"""The learning-rate schedule and the EMA of the weights."""

import torch

from train.schedule import Ema, lr_factor


def test_lr_factor_warms_up_then_decays_to_its_floor():
    assert lr_factor(0, 10, 100, 0.1) == 0.1 and lr_factor(9, 10, 100, 0.1) == 1.0
    assert abs(lr_factor(100, 10, 100, 0.1) - 0.1) < 1e-12
    assert lr_factor(50, 10, 100, 0.1) < lr_factor(20, 10, 100, 0.1)


def test_ema_averages_trained_weights_and_keeps_frozen_ones_byte_for_byte():
    model = torch.nn.Sequential(torch.nn.Linear(3, 3), torch.nn.Linear(3, 3))
    with torch.no_grad():
        model[1].weight[0, 0] = -0.0  # lerp(-0.0, -0.0) is +0.0: a frozen copy must not go through it
    model[1].requires_grad_(False)
    model.register_buffer("steps", torch.tensor(0))
    ema = Ema(model, decay=0.5)
    before = model[0].weight.detach().clone()
    with torch.no_grad():
        model[0].weight.add_(1.0)
        model.steps += 3
    ema.update(model, step=100)
    assert torch.allclose(ema.state["0.weight"], before + 0.5)
    frozen = ema.state["1.weight"]
    assert frozen.numpy().tobytes() == model[1].weight.detach().numpy().tobytes()
    assert torch.signbit(frozen[0, 0]) and int(ema.state["steps"]) == 3


def test_ema_decay_warms_up_so_early_averages_forget_the_initial_weights():
    ema = Ema(torch.nn.Linear(2, 2), decay=0.999)
    assert ema.decay_at(0) == 0.1 and abs(ema.decay_at(90) - 0.91) < 1e-12 and ema.decay_at(10**6) == 0.999
    model = torch.nn.Linear(2, 2)
    ema = Ema(model, decay=0.999)
    with torch.no_grad():
        model.weight.fill_(1.0)
    for step in range(2000):
        ema.update(model, step)
    # A fixed 0.999 would still hold 0.999^2000 = 13.5 % of the initial weights here.
    assert torch.allclose(ema.state["weight"], torch.ones(2, 2), atol=1e-3)
