"""The focus backbone: shapes, keypoint range and coordinates, FiLM start, and a localisation head that learns."""

import numpy as np
import pytest
import torch

from models.common.focus import FOCUS_SLOTS, FocusBackbone, FocusEncoder, pixel_coordinates, soft_argmax
from models.common.localization import localization_loss, mask_targets

K = len(FOCUS_SLOTS)


def test_shapes_and_keypoint_range():
    torch.manual_seed(0)
    net = FocusBackbone(dim_model=32, cond_dim=16, channels=16, map_pool=4)
    out = net(torch.randn(3, 3, 48, 64) * 3, torch.randn(3, 16))
    # Stride 4: 12 x 16 heat-map cells; pooled by 4: a 3 x 4 map -> 12 map tokens after the K slot tokens.
    assert out["heat_logits"].shape == (3, K, 12, 16)
    assert out["tokens"].shape == (3, K + 12, 32) and out["pos"].shape == (1, K + 12, 32)
    assert out["keypoints"].shape == (3, K, 2) and out["visibility_logits"].shape == (3, K)
    assert out["keypoints"].abs().max() <= 1.0
    # Odd sizes: ceil division everywhere, and the tokens still line up with their positions.
    odd = net(torch.randn(2, 3, 50, 70), torch.randn(2, 16))
    assert odd["tokens"].shape[1] == odd["pos"].shape[1]


def test_position_teacher_swaps_in_the_true_positions_only_when_asked():
    torch.manual_seed(0)
    enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4).train()
    images, cond = [torch.randn(3, 3, 48, 64) for _ in range(2)], torch.randn(3, 16)
    teacher = torch.tensor([[0.1, -0.2, 0.05, 1.0], [0.0, 0.0, 0.0, 0.0]]).expand(3, K, 4).contiguous()
    taught, _, _ = enc(images, cond, teacher=teacher, teacher_prob=1.0)
    estimated, _, aux = enc(images, cond, teacher=teacher, teacher_prob=0.0)
    from_teacher, _ = enc.position_tokens(teacher)
    # The last K tokens are the position tokens: the true positions' at probability 1, the estimate's at 0.
    torch.testing.assert_close(taught[:, -K:], from_teacher)
    assert not torch.allclose(estimated[:, -K:], from_teacher)
    torch.testing.assert_close(taught[:, :-K], estimated[:, :-K])  # the image tokens never change
    assert aux["positions"].shape == (3, K, 3)


def test_position_head_reads_the_state_only_when_built_to():
    torch.manual_seed(0)
    images, cond = [torch.randn(2, 3, 48, 64) for _ in range(2)], torch.randn(2, 16)
    enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4).eval()
    with torch.no_grad():
        here = enc(images, cond, state=torch.zeros(2, 4))[2]["positions"]
        there = enc(images, cond, state=torch.ones(2, 4))[2]["positions"]
    assert not torch.allclose(here, there)  # where the wrist camera is changes where its objects are
    with pytest.raises(ValueError, match=r"reads the state \(B, 4\), got None"):
        enc(images, cond)
    blind = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4).eval()
    assert blind.position_head[0].in_features == enc.position_head[0].in_features - 4


def test_soft_argmax_of_a_peak_is_its_cell_centre_and_maps_to_pixels():
    logits = torch.full((1, 1, 6, 8), -1e4)
    logits[0, 0, 2, 5] = 0.0
    probs, kp = soft_argmax(logits)
    assert probs.sum().item() == pytest.approx(1.0)
    # Cell (row 2, col 5) of 6 x 8: centre at x = (5.5 / 8) * 2 - 1, y = (2.5 / 6) * 2 - 1.
    assert kp[0, 0].tolist() == pytest.approx([5.5 / 8 * 2 - 1, 2.5 / 6 * 2 - 1], abs=1e-6)
    # In a 24 x 32 image each cell is 4 x 4 pixels: the centre of cell (2, 5) is pixel (x 21.5, y 9.5).
    assert pixel_coordinates(kp, 24, 32)[0, 0].tolist() == pytest.approx([21.5, 9.5], abs=1e-4)


def test_peak_window_picks_the_likelier_of_two_objects_instead_of_the_middle():
    logits = torch.full((1, 1, 8, 16), -30.0)
    logits[0, 0, 4, 2] = 1.0  # the likelier object
    logits[0, 0, 4, 13] = 0.5  # a look-alike far away
    _, whole = soft_argmax(logits)
    _, local = soft_argmax(logits, window=5)
    x_of = lambda col: (col + 0.5) / 16 * 2 - 1  # noqa: E731
    assert x_of(2) < whole[0, 0, 0].item() < x_of(13)  # the whole-map mean lands between them
    assert local[0, 0, 0].item() == pytest.approx(x_of(2), abs=1e-4)


def test_per_sample_windows_match_one_window_each_and_zero_is_the_whole_map():
    torch.manual_seed(0)
    logits = torch.randn(3, 2, 8, 16) * 3
    probs, keypoints = soft_argmax(logits, window=torch.tensor([5, 0, 3]))
    for i, window in enumerate([5, 0, 3]):
        one_probs, one_keypoints = soft_argmax(logits[i : i + 1], window=window)
        torch.testing.assert_close(probs[i : i + 1], one_probs)
        torch.testing.assert_close(keypoints[i : i + 1], one_keypoints)


def test_peak_window_per_camera_windows_each_camera_as_its_own_setting():
    """peak_window=[5, 0] gives camera 0 the keypoints of peak_window=5 and camera 1 those of the whole map."""
    images = [torch.randn(2, 3, 32, 32), torch.randn(2, 3, 32, 32)]
    cond = torch.randn(2, 16)
    keypoints = {}
    for window in (5, 0, [5, 0]):
        torch.manual_seed(0)
        enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, peak_window=window).eval()
        with torch.no_grad():
            keypoints[str(window)] = enc.focus_maps(images, cond)["keypoints"].view(2, 2, -1, 2)  # camera-major
    torch.testing.assert_close(keypoints["[5, 0]"][0], keypoints["5"][0])
    torch.testing.assert_close(keypoints["[5, 0]"][1], keypoints["0"][1])
    assert not torch.allclose(keypoints["5"][1], keypoints["0"][1])  # the windows do differ on these maps
    one_per_camera = r"vision.peak_window=\[5\] must be an integer >= 0 or a list of one per camera \(2\)"
    with pytest.raises(ValueError, match=one_per_camera):
        FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, peak_window=[5])


def test_per_map_windows_match_one_window_each():
    torch.manual_seed(0)
    logits = torch.randn(2, 3, 8, 16) * 3
    windows = torch.tensor([[5, 5, 0], [3, 0, 5]])
    probs, keypoints = soft_argmax(logits, window=windows)
    for i in range(2):
        for k in range(3):
            one_probs, one_keypoints = soft_argmax(logits[i : i + 1, k : k + 1], window=int(windows[i, k]))
            torch.testing.assert_close(probs[i : i + 1, k : k + 1], one_probs)
            torch.testing.assert_close(keypoints[i : i + 1, k : k + 1], one_keypoints)


def test_robot_window_sets_the_gripper_slot_alone_and_leaves_the_object_slots_windowed():
    """vision.robot_window: with peak_window=[5, 0] the objects' slots keep each camera's window, and the gripper slot
    (the last) takes robot_window on every camera (0 = the whole map); same weights, only the keypoint moves."""
    images = [torch.randn(2, 3, 32, 32), torch.randn(2, 3, 32, 32)]
    cond = torch.randn(2, 16)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, robot_slot=True)
    keypoints = {}
    for name, window, robot in (("camera", [5, 0], None), ("robot 0", [5, 0], 0), ("robot 3", [5, 0], 3),
                                ("all 0", 0, None), ("all 3", 3, None)):  # fmt: skip
        torch.manual_seed(0)
        enc = FocusEncoder(**kw, peak_window=window, robot_window=robot).eval()
        with torch.no_grad():
            keypoints[name] = enc.focus_maps(images, cond)["keypoints"].view(2, 2, K + 1, 2)  # camera-major
    for robot in ("robot 0", "robot 3"):
        torch.testing.assert_close(keypoints[robot][:, :, :K], keypoints["camera"][:, :, :K])
    torch.testing.assert_close(keypoints["robot 0"][:, :, K], keypoints["all 0"][:, :, K])
    torch.testing.assert_close(keypoints["robot 3"][:, :, K], keypoints["all 3"][:, :, K])
    assert not torch.allclose(keypoints["camera"][0, :, K], keypoints["all 0"][0, :, K])  # the window did cut it
    with pytest.raises(ValueError, match="robot_window=0 is the gripper slot's window"):
        FocusEncoder(**{**kw, "robot_slot": False}, robot_window=0)


def test_mask_targets_centroid_visibility_and_cell_distribution():
    masks = torch.zeros(1, K, 8, 8, dtype=torch.uint8)
    masks[0, 0, 2:4, 4:6] = 1  # a 2 x 2 square, pixels (x 4..5, y 2..3)
    dist, centroid, visible = mask_targets(masks, (4, 4))
    assert visible.tolist() == [[True, False]]
    assert pixel_coordinates(centroid, 8, 8)[0, 0].tolist() == pytest.approx([4.5, 2.5])
    assert dist[0, 0].sum().item() == pytest.approx(1.0) and dist[0, 0, 1, 2].item() == pytest.approx(1.0)


def test_film_starts_as_the_identity():
    torch.manual_seed(0)
    net = FocusBackbone(dim_model=32, cond_dim=16, channels=16).eval()
    images = torch.randn(2, 3, 32, 32)
    a, b = net(images, torch.zeros(2, 16)), net(images, torch.randn(2, 16) * 10)
    torch.testing.assert_close(a["heat_logits"], b["heat_logits"])


def _square_batch(rng: np.random.Generator, n: int, h: int = 48, w: int = 64, side: int = 6):
    """Noisy grey images with one red square at a random place, and its mask as slot 0 (slot 1 empty)."""
    images = rng.normal(0.0, 0.3, (n, 3, h, w)).astype(np.float32)
    masks = np.zeros((n, K, h, w), dtype=np.uint8)
    for i in range(n):
        y, x = rng.integers(0, h - side), rng.integers(0, w - side)
        images[i, :, y : y + side, x : x + side] = np.array([2.0, -1.0, -1.0])[:, None, None]
        masks[i, 0, y : y + side, x : x + side] = 1
    return torch.from_numpy(images), torch.from_numpy(masks)


def test_localization_head_learns_a_moving_squares_centroid_within_2_pixels():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    net = FocusBackbone(dim_model=32, cond_dim=8, channels=16, map_pool=4)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    cond = torch.zeros(16, 8)
    for _ in range(300):
        images, masks = _square_batch(rng, 16)
        loss, _ = localization_loss(net(images, cond), masks)
        opt.zero_grad()
        loss.backward()
        opt.step()
    images, masks = _square_batch(np.random.default_rng(1), 64)
    with torch.no_grad():
        out = net(images, torch.zeros(64, 8))
    _, metrics = localization_loss(out, masks)
    assert metrics["loc_px"] < 2.0, metrics
    # The empty slot is reported invisible, the square's slot visible.
    visible = torch.sigmoid(out["visibility_logits"])
    assert (visible[:, 0] > 0.5).float().mean() > 0.95 and (visible[:, 1] < 0.5).float().mean() > 0.95


def test_the_robot_slot_adds_a_supervised_gripper_map_and_feeds_the_position_head():
    from data.keys import focus_mask_key, focus_robot_key
    from models.common.localization import LocalizationConfig, localization_terms

    torch.manual_seed(0)
    enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, robot_slot=True)
    images, cond = [torch.randn(3, 3, 48, 64) for _ in range(2)], torch.randn(3, 16)
    tokens, pos, aux = enc(images, cond)
    focus = aux["focus"]
    assert focus["heat_logits"].shape[1] == K + 1 and focus["keypoints"].shape == (6, K + 1, 2)
    assert aux["positions"].shape == (3, K, 3)  # positions of the objects only; position tokens: K
    plain, _, _ = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4)(images, cond)
    assert tokens.shape[1] == plain.shape[1] + 2  # one more slot token per camera
    # The gripper's map learns its mask where the batch has one, and is left alone where it has none.
    masks = torch.zeros(3, K, 48, 64)
    masks[:, 0, 10:14, 10:14] = 1
    robot = torch.zeros(3, 1, 48, 64)
    robot[:, 0, 30:40, 40:50] = 1
    batch = {**{focus_mask_key(c): masks for c in ("top", "wrist")}}
    without, _ = localization_terms(
        LocalizationConfig(enabled=True, position_weight=0.0), batch, aux, ["top", "wrist"], "cpu"
    )
    batch.update({focus_robot_key(c): robot for c in ("top", "wrist")})
    with_robot, _ = localization_terms(
        LocalizationConfig(enabled=True, position_weight=0.0), batch, aux, ["top", "wrist"], "cpu"
    )
    assert torch.isfinite(without) and torch.isfinite(with_robot) and not torch.allclose(without, with_robot)
    with_robot.backward()
    assert enc.backbone.heat.weight.grad[K].abs().sum() > 0  # the robot map's own filter is trained


def test_positions_only_tokens_are_the_position_tokens_of_the_estimate():
    torch.manual_seed(0)
    images, cond = [torch.randn(3, 3, 48, 64) for _ in range(2)], torch.randn(3, 16)
    enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, tokens="positions").eval()
    tokens, pos, aux = enc(images, cond)
    assert tokens.shape == (3, K, 32) and pos.shape == (3, K, 32)
    seen = torch.sigmoid(aux["focus"]["visibility_logits"].float()).view(2, 3, K).amax(0)
    expected, _ = enc.position_tokens(torch.cat([aux["positions"], seen[..., None]], -1))
    torch.testing.assert_close(tokens, expected)
    with pytest.raises(ValueError, match="position_tokens=True"):
        FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, position_tokens=False, tokens="positions")


def test_a_keypoint_position_head_reads_no_appearance():
    torch.manual_seed(0)
    images, cond = [torch.randn(2, 3, 48, 64) for _ in range(2)], torch.randn(2, 16)
    enc = FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, position_from="keypoints")
    assert enc.position_head[0].in_features == 2 * K * 3  # (x, y, visibility) per camera and slot
    positions = enc(images, cond)[2]["positions"]
    positions.sum().backward()
    # Nothing of the pooled features reaches the estimate: the slot tokens' projection gets no gradient from it ...
    assert enc.backbone.slot_proj.weight.grad is None
    # ... while the heat maps that place the keypoints do.
    assert enc.backbone.heat.weight.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="position_from"):
        FocusEncoder(dim_model=32, cond_dim=16, n_cameras=2, position_from="pixels")


def test_position_swap_takes_one_camera_s_head_input_from_another_sample_in_training_only():
    from models.common.focus import swap_camera_inputs

    torch.manual_seed(0)
    per_camera = torch.arange(2 * 6 * 4, dtype=torch.float32).view(2, 6, 4)  # (cameras, batch, features)
    swapped = swap_camera_inputs(per_camera, [0.0, 1.0])
    torch.testing.assert_close(swapped[0], per_camera[0])  # the top camera untouched
    for i in range(6):  # every wrist input is another sample's wrist input, never its own
        matches = [j for j in range(6) if torch.equal(swapped[1, i], per_camera[1, j])]
        assert len(matches) == 1 and matches[0] != i
    torch.testing.assert_close(swap_camera_inputs(per_camera, [0.0, 0.0]), per_camera)

    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4)
    plain, swapping = FocusEncoder(**kw), FocusEncoder(**kw, position_swap=[0.0, 1.0])
    swapping.load_state_dict(plain.state_dict())  # the same weights: only the swap differs
    for enc in (plain, swapping):
        enc.eval()
    a, b = plain(images, cond), swapping(images, cond)
    torch.testing.assert_close(a[0], b[0])  # at run time nothing is swapped
    torch.testing.assert_close(a[2]["positions"], b[2]["positions"])
    plain.train(), swapping.train()
    a, b = plain(images, cond), swapping(images, cond)
    assert not torch.allclose(a[2]["positions"], b[2]["positions"])  # training: the head read swapped wrist inputs
    torch.testing.assert_close(a[2]["focus"]["heat_logits"], b[2]["focus"]["heat_logits"])
    for bad in (1.5, [0.3], [-0.1, 0.2], True):
        with pytest.raises(ValueError, match="position_swap"):
            FocusEncoder(**kw, position_swap=bad)


def _position_losses_add_up(aux: dict, terms: tuple[str, ...], gates: tuple[str, ...]) -> torch.Tensor:
    """localization_terms on random true positions: the mixed estimate's loss plus every named term is the loss, and
    the gates' weights are logged. -> the loss."""
    from models.common.localization import LocalizationConfig, localization_terms

    batch = {"focus.positions": torch.rand(4, K, 3) * 0.1, "focus.present": torch.ones(4, K)}
    loss, metrics = localization_terms(LocalizationConfig(weight=0.0), batch, aux, ["top", "wrist"], "cpu")
    assert {"loc_pos", *terms, *gates} <= set(metrics)
    assert loss.item() == pytest.approx(sum(metrics[k] for k in ("loc_pos", *terms)), rel=1e-5)
    return loss


def test_the_wrist_ray_estimate_has_the_geometry_s_form():
    from models.common.focus import POSITION_SCALE, WristRayHead

    torch.manual_seed(0)
    head = WristRayHead(32, n_cameras=2, heat_slots=K, n_slots=K, state_dim=4, camera=1, end_effector_dims=[0, 1, 2])
    with torch.no_grad():
        head.ee_scale.copy_(torch.tensor([0.5, -0.3, 0.2]))
    geometry = torch.randn(1, K * 3).expand(3, -1)  # one keypoint, three gripper heights
    ee = torch.tensor([[0.2, 0.1, 0.0], [0.2, 0.1, 1.0], [0.2, 0.1, 2.0]])
    at = head.estimate(geometry, ee)
    # For a fixed keypoint the estimate is affine in the gripper's height (the ray) ...
    torch.testing.assert_close(at[2] - at[1], at[1] - at[0])
    # ... and moves with the gripper's xy by the learnt scale, whatever the keypoint.
    moved = head.estimate(geometry[:1], ee[:1] + torch.tensor([[1.0, 0.0, 0.0]]))
    torch.testing.assert_close((moved - at[:1])[..., 0], torch.full((1, K), 0.5 * POSITION_SCALE))
    for bad in (dict(camera=2), dict(end_effector_dims=[0, 1, 4]), dict(end_effector_dims=[0, 0, 1])):
        kw = dict(n_cameras=2, heat_slots=K, n_slots=K, state_dim=4, camera=1, end_effector_dims=[0, 1, 2])
        with pytest.raises(ValueError):
            WristRayHead(32, **{**kw, **bad})


def test_the_wrist_ray_form_learns_a_wrist_camera_s_ray_that_a_plain_head_only_approximates():
    """A camera fixed to a gripper that keeps its orientation: the object is at the gripper's xy plus its height
    times a function of the keypoint. The ray head fits that from 512 samples far better than an MLP of the same
    width over [keypoint, state] in the same steps."""
    from models.common.focus import POSITION_SCALE, WristRayHead

    torch.manual_seed(0)
    n = 512
    kp = torch.rand(n, 2) * 2 - 1
    ee = torch.cat([torch.rand(n, 2) * 2 - 1, torch.rand(n, 1) * 2], dim=1)  # normalised xy, height 0..2
    direction = torch.stack([0.6 * kp[:, 0], 0.4 * kp[:, 1] + 0.3], dim=1)  # the ray's xy per unit of height
    target_xy = 0.15 * ee[:, :2] + ee[:, 2:3] * direction * 0.1  # m
    target = torch.cat([target_xy, torch.full((n, 1), 0.02)], dim=1)[:, None].expand(n, K, 3)
    geometry = torch.cat([kp, torch.ones(n, 1)], dim=1).repeat(1, K)
    ray = WristRayHead(32, n_cameras=1, heat_slots=K, n_slots=K, state_dim=3, camera=0, end_effector_dims=[0, 1, 2])
    plain = torch.nn.Sequential(torch.nn.Linear(K * 3 + 3, 32), torch.nn.ReLU(), torch.nn.Linear(32, K * 3))
    errors = {}
    for name, net, predict in (
        ("ray", ray, lambda: ray.estimate(geometry, ee)),
        ("plain", plain, lambda: plain(torch.cat([geometry, ee], 1)).view(n, K, 3) * POSITION_SCALE),
    ):
        opt = torch.optim.Adam(net.parameters(), lr=3e-3)
        for _ in range(600):
            loss = (predict() - target).abs().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        errors[name] = (predict() - target).norm(dim=-1).mean().item()
    assert errors["ray"] < 0.6 * errors["plain"], errors
    assert errors["ray"] < 0.004, errors  # m


def test_a_wrist_ray_encoder_mixes_two_estimates_each_trained_on_its_own():
    torch.manual_seed(0)
    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    state = torch.randn(4, 4)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4, wrist_camera=1)
    plain, swapping = FocusEncoder(**kw).eval(), FocusEncoder(**kw, position_swap=[0.0, 1.0]).eval()
    swapping.load_state_dict(plain.state_dict())
    aux = plain(images, cond, state=state)[2]
    head, wrist, gate = aux["position_branches"]["head"], aux["position_branches"]["wrist"], aux["wrist_gate"]
    assert gate.shape == (4, K) and ((gate > 0) & (gate < 1)).all()
    torch.testing.assert_close(aux["positions"], head + gate[..., None] * (wrist - head))
    # Training with the wrist input swapped: the mix reads the swapped input, the ray's own estimate the one seen.
    plain.train(), swapping.train()
    a, b = plain(images, cond, state=state)[2], swapping(images, cond, state=state)[2]
    torch.testing.assert_close(a["position_branches"]["wrist"], b["position_branches"]["wrist"])
    assert not torch.allclose(a["positions"], b["positions"])
    _position_losses_add_up(b, ("loc_pos_head", "loc_pos_wrist"), ("wrist_gate",))
    with pytest.raises(ValueError, match="end_effector_dims"):
        FocusEncoder(**{**kw, "state_dim": 0})


def _pinhole(eye: torch.Tensor, centre: torch.Tensor, fovy_deg: float = 45.0, aspect: float = 4 / 3):
    """(n, 3) world points -> (n, 2) keypoints in [-1, 1] of a pinhole camera at `eye` looking at `centre`."""
    forward = (centre - eye) / (centre - eye).norm()
    right = torch.linalg.cross(forward, torch.tensor([0.0, 0.0, 1.0]))
    right = right / right.norm()
    down = torch.linalg.cross(forward, right)
    half_y = torch.tan(torch.tensor(fovy_deg / 2).deg2rad())

    def project(points: torch.Tensor) -> torch.Tensor:
        ray = points - eye
        depth = ray @ forward
        return torch.stack([(ray @ right) / depth / (half_y * aspect), (ray @ down) / depth / half_y], 1)

    return project


def test_the_table_lift_reads_each_slot_s_own_keypoint_alone_and_learns_a_fixed_camera_s_homography():
    """vision.table_lift: a pinhole camera looking down at the table at an angle maps a resting object's position to
    its keypoint; the lift inverts that (to < 5 mm on held-out points) from the one keypoint of the slot, and no other
    slot's keypoint (nor the gripper slot's) moves its estimate."""
    from models.common.focus import TableLift

    torch.manual_seed(0)
    lift = TableLift(64, heat_slots=K + 1, n_slots=K, camera=0)
    geometry = torch.rand(5, (K + 1) * 3)
    moved = geometry.clone()
    moved[:, 3:] = torch.rand(5, K * 3)  # every slot but the first, the gripper slot included
    torch.testing.assert_close(lift(geometry)[:, 0], lift(moved)[:, 0])
    assert not torch.allclose(lift(geometry)[:, 1], lift(moved)[:, 1])

    # The tabletop's top camera: 0.5 m up and 0.3 m back, looking at the table's centre, 45 degrees fovy, 4:3.
    project = _pinhole(torch.tensor([0.0, -0.3, 0.5]), torch.tensor([0.0, 0.015, 0.0]))

    def keypoints(xy: torch.Tensor) -> torch.Tensor:  # (n, 2) on the table -> (n, 2) in [-1, 1]
        return project(torch.cat([xy, torch.zeros(len(xy), 1)], 1))

    def sample(n: int) -> tuple[torch.Tensor, torch.Tensor]:
        xy = torch.rand(n, K, 2) * torch.tensor([0.5, 0.4]) - torch.tensor([0.25, 0.2])
        kp = keypoints(xy.reshape(-1, 2)).view(n, K, 2)
        geom = torch.cat([kp, torch.ones(n, K, 1)], -1)
        geom = torch.cat([geom, torch.rand(n, 1, 3)], 1).reshape(n, -1)  # the gripper slot: noise
        heights = torch.tensor([0.02, 0.035])  # each slot's own resting height
        return geom, torch.cat([xy, heights.expand(n, K)[..., None]], -1)

    assert keypoints(torch.tensor([[0.25, 0.2], [-0.25, -0.2]])).abs().max() <= 1.0  # the table's corners in view
    train, truth = sample(2048)
    opt = torch.optim.Adam(lift.parameters(), lr=3e-3)
    for _ in range(800):
        loss = (lift(train) - truth).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    held, held_truth = sample(256)
    error = (lift(held) - held_truth).norm(dim=-1)
    assert error.median().item() < 0.005, error.median().item()  # m


def test_the_relative_table_lift_cancels_a_moved_camera_that_the_plain_lift_maps_to_the_old_place():
    """vision.table_lift_relative: the lift reads each slot's keypoint minus the gripper's, plus the state, so a shift
    of the whole view leaves it exactly where it was; trained on a fixed camera whose images were shifted (the
    `geometric` augmentation), it places table points seen by a re-mounted camera (2 cm and 0.05 rad, as the `camera`
    preset) far better than the plain lift trained on the same samples."""
    from models.common.focus import TableLift

    torch.manual_seed(0)
    lift = TableLift(64, heat_slots=K + 1, n_slots=K, camera=0, relative=True, state_dim=4)
    geometry, state = torch.rand(5, (K + 1) * 3), torch.randn(5, 4)
    shifted = geometry.view(5, K + 1, 3).clone()
    shifted[..., :2] += torch.tensor([0.1, -0.07])  # every keypoint alike, the gripper's included
    torch.testing.assert_close(lift(geometry, state), lift(shifted.view(5, -1), state))
    moved_state = state.clone()
    moved_state[:, 0] += 1.0  # the gripper elsewhere: the same keypoint offsets mean another place
    assert not torch.allclose(lift(geometry, moved_state), lift(geometry, state))
    for bad in (dict(heat_slots=K), dict(state_dim=2)):
        with pytest.raises(ValueError, match="relative table lift"):
            TableLift(64, **{"heat_slots": K + 1, "n_slots": K, "camera": 0, "relative": True, "state_dim": 4, **bad})
    with pytest.raises(ValueError, match="needs the state"):
        lift(geometry)

    nominal = _pinhole(torch.tensor([0.0, -0.3, 0.5]), torch.tensor([0.0, 0.015, 0.0]))
    remounted = _pinhole(torch.tensor([0.02, -0.32, 0.51]), torch.tensor([0.03, 0.04, 0.0]))  # ~0.05 rad, 2 cm
    ee_mean, ee_std = torch.tensor([0.0, 0.0, 0.15]), torch.tensor([0.15, 0.12, 0.06])

    def sample(n: int, project, shift: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        xy = torch.rand(n, K, 2) * torch.tensor([0.5, 0.4]) - torch.tensor([0.25, 0.2])
        heights = torch.tensor([0.02, 0.035]).expand(n, K)[..., None]  # each slot's own resting height
        truth = torch.cat([xy, heights], -1)
        ee = ee_mean + (torch.rand(n, 3) * 2 - 1) * ee_std * 1.5
        kp = project(torch.cat([truth.reshape(-1, 3), ee])).view(-1, 2)
        kp = torch.cat([kp[: n * K].view(n, K, 2), kp[n * K :].view(n, 1, 2)], 1)
        kp = kp + (torch.rand(n, 1, 2) * 2 - 1) * shift  # the whole image shifted alike
        geom = torch.cat([kp, torch.ones(n, K + 1, 1)], -1).reshape(n, -1)
        state = torch.cat([(ee - ee_mean) / ee_std, torch.rand(n, 1)], 1)  # + the gripper's opening
        return geom, state, truth

    plain = TableLift(64, heat_slots=K + 1, n_slots=K, camera=0)
    train_geom, train_state, truth = sample(2048, nominal, shift=0.12)  # up to 6 % of the side, as `geometric`
    errors = {}
    for name, model in (("plain", plain), ("relative", lift)):
        opt = torch.optim.Adam(model.parameters(), lr=3e-3)
        for _ in range(800):
            loss = (model(train_geom, train_state) - truth).abs().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        held_geom, held_state, held_truth = sample(256, remounted, shift=0.0)
        errors[name] = (model(held_geom, held_state) - held_truth).norm(dim=-1).median().item()
    # Measured: relative 1.2 cm, plain 3.7 cm (what is left is the move's rotation and the gripper off the table).
    assert errors["relative"] < 0.02 and errors["relative"] < errors["plain"] / 2, errors  # m


def test_a_wrist_ray_encoder_with_the_table_lift_mixes_three_estimates_by_one_softmax():
    torch.manual_seed(0)
    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    state = torch.randn(4, 4)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4, wrist_camera=1)
    enc = FocusEncoder(**kw, lift_camera=0, position_swap=[0.0, 1.0]).train()
    aux = enc(images, cond, state=state)[2]
    branches = aux["position_branches"]
    assert set(branches) == {"head", "wrist", "lift"}
    ray_w, lift_w = aux["wrist_gate"], aux["lift_gate"]
    assert ((ray_w > 0) & (lift_w > 0) & (ray_w + lift_w < 1)).all()
    # In training the mix reads the swapped wrist input, not the ray as seen (the branch its own loss trains).
    head, wrist, lift = (branches[n] for n in ("head", "wrist", "lift"))
    as_seen = head + ray_w[..., None] * (wrist - head) + lift_w[..., None] * (lift - head)
    assert not torch.allclose(aux["positions"], as_seen, atol=1e-4)
    enc.eval()
    aux = enc(images, cond, state=state)[2]
    head, wrist, lift = (aux["position_branches"][n] for n in ("head", "wrist", "lift"))
    ray_w, lift_w = aux["wrist_gate"][..., None], aux["lift_gate"][..., None]
    torch.testing.assert_close(aux["positions"], head + ray_w * (wrist - head) + lift_w * (lift - head))
    enc.train()
    b = enc(images, cond, state=state)[2]
    loss = _position_losses_add_up(b, ("loc_pos_head", "loc_pos_wrist", "loc_pos_lift"), ("wrist_gate", "lift_gate"))
    loss.backward()
    assert enc.wrist.lift.mlp[0].weight.grad.abs().sum() > 0
    # Without the lift the gate's softmax over (head, ray) is the sigmoid: the same parameters as before the field.
    plain = FocusEncoder(**kw).eval()
    assert plain.wrist.gate[-1].out_features == K and plain.wrist.lift is None
    for bad in (dict(lift_camera=1), dict(lift_camera=2), dict(lift_camera=0, wrist_mix="precision")):
        with pytest.raises(ValueError, match="table_lift camera"):
            FocusEncoder(**kw, **bad)
    with pytest.raises(ValueError, match="needs wrist_camera"):
        FocusEncoder(**{**kw, "wrist_camera": None}, lift_camera=0)


def test_both_table_lifts_enter_the_gate_as_separate_estimates_and_the_gate_reads_their_disagreement():
    """vision.table_lift_both: the plain lift (the slot's own keypoint) and the relative one (against the gripper's)
    are two estimates in one softmax with the head's and the ray's, each trained on its own, and the gate's last
    input block is |relative - plain|: what says the camera moved (the plain one follows the keypoint) or the
    gripper's keypoint is off."""
    from models.common.focus import WristRayHead

    torch.manual_seed(0)
    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    state = torch.randn(4, 4)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4, wrist_camera=1,
              robot_slot=True, lift_camera=0, lift_relative=True)  # fmt: skip
    enc = FocusEncoder(**kw, lift_both=True).eval()
    assert enc.wrist.lift.relative and not enc.wrist.plain_lift.relative
    aux = enc(images, cond, state=state)[2]
    branches = aux["position_branches"]
    assert set(branches) == {"head", "wrist", "lift", "lift_plain"}
    weights = [aux[g] for g in ("wrist_gate", "lift_gate", "lift_plain_gate")]
    assert all((w > 0).all() for w in weights) and (sum(weights) < 1).all()
    head = branches["head"]
    names = ("wrist", "lift", "lift_plain")
    mixed = head + sum(w[..., None] * (branches[n] - head) for w, n in zip(weights, names, strict=True))
    torch.testing.assert_close(aux["positions"], mixed)
    assert not torch.allclose(branches["lift"], branches["lift_plain"])
    enc.train()
    loss = _position_losses_add_up(
        enc(images, cond, state=state)[2], ("loc_pos_head", "loc_pos_wrist", "loc_pos_lift", "loc_pos_lift_plain"),
        ("wrist_gate", "lift_gate", "lift_plain_gate"),
    )  # fmt: skip
    loss.backward()
    assert enc.wrist.plain_lift.mlp[0].weight.grad.abs().sum() > 0 and enc.wrist.lift.ee_scale.grad.abs().sum() > 0

    # The gate reading the lifts' disagreement alone: moving the head's estimate leaves it, moving one lift does not.
    heat, n = K + 1, K
    ray = WristRayHead(32, 2, heat, n, 4, 1, [0, 1, 2], lift_camera=0, lift_relative=True, lift_both=True)
    last = n * 3
    with torch.no_grad():
        ray.gate[0].weight[:, :-last] = 0
    geometry, visible = torch.rand(2, 4, heat * 3), torch.rand(2, 4, heat)
    base = ray(torch.zeros(4, n, 3), geometry, geometry, visible, state)
    moved_head = ray(torch.full((4, n, 3), 0.3), geometry, geometry, visible, state)
    torch.testing.assert_close(base["lift_gate"], moved_head["lift_gate"])
    with torch.no_grad():
        ray.plain_lift.mlp[-1].bias += 1.0
    moved_lift = ray(torch.zeros(4, n, 3), geometry, geometry, visible, state)
    assert not torch.allclose(base["lift_gate"], moved_lift["lift_gate"])
    with pytest.raises(ValueError, match="lift_both keeps the plain lift"):
        FocusEncoder(**{**kw, "lift_relative": False}, lift_both=True)


def test_the_gripper_jitter_moves_only_the_gripper_keypoint_the_relative_lift_mixes_and_only_in_training():
    """vision.gripper_jitter: in its share of the training samples the gripper slot's keypoint moves by up to
    GRIPPER_JITTER_SIZE per axis (the objects' slots and every visibility untouched); the gate's mix reads the moved
    one, the relative lift's own loss the keypoint as seen, and at evaluation nothing moves."""
    from models.common.focus import GRIPPER_JITTER_SIZE, jitter_gripper_keypoint

    torch.manual_seed(0)
    geometry = torch.rand(256, (K + 1) * 3)
    moved = jitter_gripper_keypoint(geometry, K, 0.5)
    before, after = geometry.view(256, K + 1, 3), moved.view(256, K + 1, 3)
    torch.testing.assert_close(after[:, :K], before[:, :K])
    torch.testing.assert_close(after[..., 2], before[..., 2])
    offset = (after[:, K, :2] - before[:, K, :2]).abs()
    changed = (offset > 0).any(-1).float().mean().item()
    assert 0.35 < changed < 0.65 and offset.max().item() <= GRIPPER_JITTER_SIZE + 1e-6
    assert jitter_gripper_keypoint(geometry, K, 0.0) is geometry

    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    state = torch.randn(4, 4)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4, wrist_camera=1,
              robot_slot=True, lift_camera=0, lift_relative=True, lift_both=True)  # fmt: skip
    enc = FocusEncoder(**kw, gripper_jitter=1.0).train()

    def mixed_and_as_seen() -> tuple[torch.Tensor, torch.Tensor]:
        """-> the encoder's mix, and the same weights' mix of the branches as seen."""
        aux = enc(images, cond, state=state)[2]
        branches, head = aux["position_branches"], aux["position_branches"]["head"]
        gates = ("wrist_gate", "lift_gate", "lift_plain_gate")
        pairs = zip(gates, ("wrist", "lift", "lift_plain"), strict=True)
        return aux["positions"], head + sum(aux[g][..., None] * (branches[n] - head) for g, n in pairs)

    mixed, as_seen = mixed_and_as_seen()
    assert not torch.allclose(mixed, as_seen, atol=1e-5)  # the mix read the moved keypoint
    enc.eval()
    mixed, as_seen = mixed_and_as_seen()
    torch.testing.assert_close(mixed, as_seen)
    torch.testing.assert_close(enc(images, cond, state=state)[2]["positions"], mixed)
    with pytest.raises(ValueError, match="gripper_jitter moves the gripper keypoint"):
        FocusEncoder(**{**kw, "lift_relative": False, "lift_both": False}, gripper_jitter=0.3)


def test_a_precision_mixed_wrist_ray_weighs_each_estimate_by_its_predicted_scale_and_reads_the_unswapped_input():
    torch.manual_seed(0)
    images, cond = [torch.randn(4, 3, 48, 64) for _ in range(2)], torch.randn(4, 16)
    state = torch.randn(4, 4)
    kw = dict(dim_model=32, cond_dim=16, n_cameras=2, channels=16, map_pool=4, state_dim=4, wrist_camera=1)
    plain = FocusEncoder(**kw, wrist_mix="precision").train()
    swapping = FocusEncoder(**kw, wrist_mix="precision", position_swap=[0.0, 1.0]).train()
    swapping.load_state_dict(plain.state_dict())
    a, b = plain(images, cond, state=state)[2], swapping(images, cond, state=state)[2]
    log_b = b["position_log_scales"]
    assert log_b.shape == (4, K, 2)
    # The ray's weight is its share of the two precisions, b_head^2 / (b_head^2 + b_ray^2) ...
    share = log_b[..., 0].exp() ** 2 / (log_b[..., 0].exp() ** 2 + log_b[..., 1].exp() ** 2)
    torch.testing.assert_close(b["wrist_gate"], share.detach())
    # ... and the ray it trusts is the one from the wrist input as seen; a swapped wrist input moves the mix.
    torch.testing.assert_close(a["position_branches"]["wrist"], b["position_branches"]["wrist"])
    assert not torch.allclose(a["positions"], b["positions"])
    # The mixed estimate's loss never reaches the scales (the weight is detached): only their likelihood does.
    head, wrist = b["position_branches"]["head"], b["position_branches"]["wrist"]
    b["positions"].sum().backward(retain_graph=True)
    assert swapping.wrist.gate[0].weight.grad is None or swapping.wrist.gate[0].weight.grad.abs().sum() == 0
    assert head.requires_grad and wrist.requires_grad
    loss = _position_losses_add_up(b, ("loc_pos_head", "loc_pos_wrist", "loc_pos_nll"), ("wrist_gate",))
    swapping.zero_grad()
    loss.backward()
    assert swapping.wrist.gate[0].weight.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="mix="):
        FocusEncoder(**kw, wrist_mix="average")


def test_the_scale_likelihood_learns_each_estimate_s_own_error_and_never_moves_the_estimates():
    from models.common.focus import POSITION_SCALE
    from models.common.localization import position_scale_loss

    torch.manual_seed(0)
    n = 256
    target = torch.rand(n, K, 3) * 0.1
    # Two estimates: one 0.5 cm off on every axis, one 3 cm off; the scales should learn those errors.
    estimates = torch.stack([target + 0.005, target - 0.03], dim=2).requires_grad_(True)
    present = torch.ones(n, K)
    present[:, -1] = 0  # an absent slot contributes nothing
    log_scales = torch.zeros(1, K, 2, requires_grad=True)
    opt = torch.optim.Adam([log_scales], lr=0.05)
    for _ in range(400):
        loss = position_scale_loss(log_scales.expand(n, -1, -1), estimates, target, present)
        opt.zero_grad()
        loss.backward()
        opt.step()
    learnt = log_scales.detach().exp()[0, :-1] * POSITION_SCALE  # m
    torch.testing.assert_close(learnt[:, 0], torch.full((K - 1,), 0.005), rtol=0.05, atol=0)
    torch.testing.assert_close(learnt[:, 1], torch.full((K - 1,), 0.03), rtol=0.05, atol=0)
    assert estimates.grad is None
    # The precision share then gives the precise estimate the weight: 0.03^2 / (0.005^2 + 0.03^2) ~ 0.97.
    share = learnt[:, 1] ** 2 / (learnt[:, 0] ** 2 + learnt[:, 1] ** 2)
    assert (share > 0.95).all()


def test_the_gripper_swap_gives_the_relative_lift_another_as_rendered_sample_s_gripper_in_training_only():
    """vision.gripper_swap: gripper_swap_rows pairs an as-rendered sample only with another as-rendered one (the
    others keep their own row); the relative lift then reads that sample's gripper slot and state beside its own
    target's keypoint, in the mix and in its own loss alike; without as-rendered samples, or at evaluation, nothing
    is swapped."""
    from models.common.focus import WristRayHead, gripper_swap_rows, with_gripper_of

    torch.manual_seed(0)
    rendered = torch.rand(400) < 0.5
    rows = gripper_swap_rows(rendered, 1.0)
    idx = torch.arange(400)
    assert torch.equal(rows[~rendered], idx[~rendered])  # a warped sample keeps its own gripper
    assert rendered[rows[rendered]].all()  # paired with an as-rendered sample only
    assert (rows[rendered] != idx[rendered]).all()  # another sample, never itself
    half = gripper_swap_rows(rendered, 0.5)
    assert 0.4 < (half[rendered] != idx[rendered]).float().mean().item() < 0.6
    assert torch.equal(gripper_swap_rows(rendered, 0.0), idx)
    one = torch.zeros(400, dtype=torch.bool)
    one[7] = True
    assert torch.equal(gripper_swap_rows(one, 1.0), idx)  # nobody to pair with
    geometry = torch.rand(400, (K + 1) * 3)
    moved = with_gripper_of(geometry, rows, K).view(400, K + 1, 3)
    torch.testing.assert_close(moved[:, :K], geometry.view(400, K + 1, 3)[:, :K])
    torch.testing.assert_close(moved[:, K], geometry.view(400, K + 1, 3)[rows, K])

    heat, n, b = K + 1, K, 6
    ray = WristRayHead(32, 2, heat, n, 4, 1, [0, 1, 2], lift_camera=0, lift_relative=True, gripper_swap=1.0).train()
    geometry, visible, state = torch.rand(2, b, heat * 3), torch.rand(2, b, heat), torch.randn(b, 4)
    head, everyone = torch.zeros(b, n, 3), torch.ones(b, dtype=torch.bool)
    torch.manual_seed(1)
    swapped = ray(head, geometry, geometry, visible, state, everyone)
    torch.manual_seed(1)
    rows = gripper_swap_rows(everyone, 1.0)
    expected = ray.lift(with_gripper_of(geometry[0], rows, n), state[rows])
    torch.testing.assert_close(swapped["position_branches"]["lift"], expected)  # the lift's own loss reads it
    plain = ray.lift(geometry[0], state)
    assert not torch.allclose(expected, plain)
    mix = head + swapped["wrist_gate"][..., None] * (swapped["position_branches"]["wrist"] - head)
    mix = mix + swapped["lift_gate"][..., None] * (expected - head)
    torch.testing.assert_close(swapped["positions"], mix)  # and so does the mix
    for as_rendered, mode in ((torch.zeros(b, dtype=torch.bool), "train"), (None, "train"), (everyone, "eval")):
        getattr(ray, mode)()
        out = ray(head, geometry, geometry, visible, state, as_rendered)
        torch.testing.assert_close(out["position_branches"]["lift"], plain)
    with pytest.raises(ValueError, match="gripper_swap gives a relative lift another sample's gripper"):
        WristRayHead(32, 2, heat, n, 4, 1, [0, 1, 2], lift_camera=0, gripper_swap=0.5)
