"""Networks: shapes at the paper's size, validation at construction, PatchGAN locality, dropout control."""

import dataclasses
from pathlib import Path

import pytest
import torch

from streetlib.errors import StreetlibError
from streetlib.nn import define_autoencoder, define_discriminator, define_generator, define_networks
from streetlib.nn.blocks import ControlledDropout
from streetlib.profile import (
    AutoencoderOptions,
    DiscriminatorOptions,
    GeneratorOptions,
    Profile,
    load_profile,
)

TINY_AE = AutoencoderOptions(width=2, max_width=4, res_blocks=1, feature_channels=3)
TINY_G = GeneratorOptions(width=4, max_width=8, down_blocks=2, res_blocks=6,
                          dropout_res_blocks=(0, 1, 2, 3, 4, 5), dropout_up_blocks=(0, 1))
TINY_D = DiscriminatorOptions(width=2, max_width=4, patch_px=64, head_blocks=1)


def _lively(module: torch.nn.Module) -> torch.nn.Module:
    """Conv weights ~ N(0, 1/fan-in), so that a change of the input reaches the output by far more
    than float noise (the training init, N(0, 0.02), shrinks it to ~1e-7 through a few layers)."""
    for m in module.modules():
        if isinstance(m, torch.nn.Conv2d):
            torch.nn.init.kaiming_normal_(m.weight, nonlinearity="linear")
    return module


def test_shapes_512_to_64_to_512():
    torch.manual_seed(0)
    ae = define_autoencoder(3, TINY_AE, 512).eval()
    g = define_generator(3, TINY_G, 512).eval()
    d = define_discriminator(3, TINY_D, 512).eval()
    x = torch.rand(1, 3, 512, 512)
    with torch.no_grad():
        recon, features = ae(x)
        y = g(features)
        scores = d(y, features)
    assert features.shape == (1, 3, 64, 64)
    assert features.abs().max() <= 1.0
    assert recon.shape == (1, 3, 512, 512)
    assert y.shape == (1, 1, 512, 512) and y.abs().max() <= 1.0
    assert scores.shape == (1, 1, 8, 8)  # one score per 64 x 64 patch


@pytest.mark.parametrize(
    "build, match",
    [
        (lambda: define_autoencoder(3, TINY_AE, 100), "multiple of 8"),
        (lambda: define_generator(3, TINY_G, 100), "multiple of 8"),
        (lambda: define_discriminator(3, TINY_D, 96), "patch_px"),
        (lambda: define_discriminator(3, dataclasses.replace(TINY_D, patch_px=12), 96), "patch_px"),
        (lambda: define_discriminator(3, dataclasses.replace(TINY_D, patch_stride_px=20), 128), "patch_stride_px"),
        (lambda: define_discriminator(3, dataclasses.replace(TINY_D, patch_stride_px=48), 128), "patch_stride_px"),
        (lambda: define_discriminator(3, dataclasses.replace(TINY_D, patch_stride_px=-8), 128), "patch_stride_px"),
        (lambda: define_discriminator(3, dataclasses.replace(TINY_D, patch_stride_px=32, scores="position"), 128),
         "non-overlapping"),
        (lambda: define_generator(3, dataclasses.replace(TINY_G, down_blocks=4), 128), "down_blocks"),
        (lambda: define_generator(3, dataclasses.replace(TINY_G, dropout_res_blocks=(6,)), 128), "dropout_res_blocks"),
        (lambda: define_generator(3, dataclasses.replace(TINY_G, dropout_up_blocks=(5,)), 128), "dropout_up_blocks"),
    ],
)
def test_sizes_are_validated_with_one_clear_line(build, match):
    with pytest.raises(StreetlibError, match=match) as info:
        build()
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("path", sorted([*Path("configs").glob("*.yaml"), *Path("benchmarks/profiles").glob("*.yaml")]),
                         ids=str)
def test_every_profile_loads_and_builds(path):
    profile = load_profile(path)
    nets = define_networks(profile)
    assert set(nets) == {"autoencoder", "generator", "discriminator"}
    size = min(profile.tile_size_px, 128)  # a paper-size network's shapes, on a smaller tile
    f = torch.zeros(1, profile.generator_input_channels, size // 8, size // 8)
    with torch.no_grad():
        assert nets["generator"].eval()(f).shape[-2:] == (size, size)


def test_the_paper_profile_keeps_the_papers_values():
    paper = load_profile("configs/paper.yaml")
    assert paper.tile_size_px == 512 and paper.discriminator.patch_px == 64
    assert paper.train_autoencoder.optim.lr == 2e-4 and paper.train_autoencoder.optim.betas == (0.5, 0.999)
    assert len(paper.generator.dropout_res_blocks) == 6 and len(paper.generator.dropout_up_blocks) == 2
    assert paper.discriminator.dropout == 0.5 and paper.train_cgan.l1_weight == 0.0


def test_profile_typo_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ngenerator:\n  widht: 3\n")
    with pytest.raises(StreetlibError, match="unknown key 'generator.widht'"):
        load_profile(bad)


def test_patchgan_scores_each_patch_on_its_own():
    torch.manual_seed(0)
    d = _lively(define_discriminator(3, dataclasses.replace(TINY_D, patch_px=16), 32).eval())
    y, f = torch.rand(1, 1, 32, 32), torch.rand(1, 3, 4, 4)
    with torch.no_grad():
        before = d(y, f)
        y2 = y.clone()
        y2[..., :16, 16:] = 0  # change the top-right patch only
        after = d(y2, f)
        f2 = f.clone()
        f2[..., 2:, :2] = 0  # change the F_s of the bottom-left patch only
        cond = d(y, f2)
    # a patch's score moves by ~1e-1 when its input changes, by float noise at most when it does not
    changed = ((before - after).abs() > 1e-5)[0, 0]
    assert changed.tolist() == [[False, True], [False, False]]
    assert ((before - cond).abs() > 1e-5)[0, 0].tolist() == [[False, False], [True, False]]


def test_overlapping_patches_score_the_seams_between_patches():
    torch.manual_seed(0)
    tiled = _lively(define_discriminator(3, dataclasses.replace(TINY_D, patch_px=16), 32).eval())
    overlapping = define_discriminator(3, dataclasses.replace(TINY_D, patch_px=16, patch_stride_px=8), 32).eval()
    overlapping.load_state_dict(tiled.state_dict())  # the stride is not a weight: same D, more patches
    y, f = torch.rand(1, 1, 32, 32), torch.rand(1, 3, 4, 4)
    with torch.no_grad():
        scores = overlapping(y, f)
        assert scores.shape == (1, 1, 3, 3)
        # the tiling patches are among them (scored in a batch of 9 patches instead of 4: float noise apart)
        torch.testing.assert_close(scores[..., ::2, ::2], tiled(y, f), rtol=0, atol=1e-6)
        y2 = y.clone()
        y2[..., 14:18, 14:18] = 0  # a change where the four tiling patches meet
        changed = ((overlapping(y2, f) - scores).abs() > 1e-5)[0, 0]
    assert changed[1, 1]  # the centre patch holds the whole change; the tiling patches each see a quarter


def test_generator_block_names_and_groups():
    g = define_generator(3, TINY_G, 128)
    assert list(g.dropout_layers()) == [f"res{i}" for i in range(6)] + [f"up{i}" for i in range(5)]
    assert g.resolve_blocks("structure") == [f"res{i}" for i in range(6)]
    assert g.resolve_blocks("texture") == ["up0", "up1"]
    assert g.resolve_blocks("all") == g.resolve_blocks("structure") + g.resolve_blocks("texture")
    with pytest.raises(StreetlibError, match="unknown generator blocks"):
        g.resolve_blocks(["res9"])
    # only the configured blocks train with dropout
    rates = {name: layer.p for name, layer in g.dropout_layers().items()}
    assert rates == {**{f"res{i}": 0.5 for i in range(6)}, "up0": 0.5, "up1": 0.5, "up2": 0.0, "up3": 0.0, "up4": 0.0}


def test_sampling_keeps_batchnorm_in_eval_and_restores_state():
    g = define_generator(3, TINY_G, 64).train()
    f = torch.rand(2, 3, 8, 8)
    with torch.no_grad():
        g(f)  # move the running statistics away from their initial values
    buffers = {k: v.clone() for k, v in g.state_dict().items()}
    with torch.no_grad(), g.sampling(0.9, ["res0", "up3"], torch.Generator().manual_seed(0)):
        assert not g.training
        layers = g.dropout_layers()
        assert layers["res0"].p == 0.9 and layers["up3"].forced and layers["res1"].p == 0.0
        g(f)
    assert g.training and g.dropout_layers()["res0"].p == 0.5 and not g.dropout_layers()["up3"].forced
    for key, value in g.state_dict().items():
        assert torch.equal(value, buffers[key]), key  # BatchNorm statistics untouched by sampling


def test_controlled_dropout():
    x = torch.ones(1000)
    layer = ControlledDropout(0.5).eval()
    assert torch.equal(layer(x), x)  # eval: off
    layer.forced = True
    layer.generator = torch.Generator().manual_seed(1)
    y = layer(x)
    assert set(y.unique().tolist()) == {0.0, 2.0}  # inverted dropout keeps the expectation
    layer.generator = torch.Generator().manual_seed(1)
    assert torch.equal(layer(x), y)  # seeded
    with pytest.raises(ValueError):
        ControlledDropout(1.0)


def test_default_profile_options_are_the_papers_where_stated():
    p = Profile(name="x")
    assert p.tile_size_px == 512 and p.discriminator.patch_px == 64 and p.generator.train_dropout == 0.5
    assert p.encoding.channels == 3


def test_discriminator_options_norm_and_position_scores():
    opts = dataclasses.replace(TINY_D, patch_px=16, norm="none", scores="position")
    d = define_discriminator(3, opts, 32).eval()
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in d.modules())
    with torch.no_grad():
        scores = d(torch.rand(2, 1, 32, 32), torch.rand(2, 3, 4, 4))
    assert scores.shape == (2, 1, 4, 4)  # one score per 1/8-resolution position, patches stitched back


def test_spectral_discriminator_bounds_every_conv_and_round_trips(tmp_path):
    opts = dataclasses.replace(TINY_D, patch_px=16, norm="spectral")
    d = define_discriminator(3, opts, 32)
    convs = [m for m in d.modules() if isinstance(m, torch.nn.Conv2d)]
    assert convs and all(torch.nn.utils.parametrize.is_parametrized(m, "weight") for m in convs)
    assert not any(isinstance(m, (torch.nn.BatchNorm2d, torch.nn.InstanceNorm2d)) for m in d.modules())
    y, f = torch.rand(2, 1, 32, 32), torch.rand(2, 3, 4, 4)
    d.train()
    for _ in range(30):  # power iteration converges while training runs
        d(y, f)
    for m in convs:
        sigma = torch.linalg.matrix_norm(m.weight.detach().flatten(1), ord=2)
        assert sigma <= 1.05
    torch.save(d.state_dict(), tmp_path / "d.pt")
    again = define_discriminator(3, opts, 32)
    again.load_state_dict(torch.load(tmp_path / "d.pt", weights_only=True))
    d.eval(), again.eval()
    with torch.no_grad():
        torch.testing.assert_close(d(y, f), again(y, f), rtol=0, atol=1e-6)


def test_profile_extends_another_and_overrides_only_what_it_names(tmp_path):
    from streetlib.profile import load_profile

    (tmp_path / "base.yaml").write_text("name: base\ntile_size_px: 64\ndiscriminator: {width: 8, max_width: 32}\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "child.yaml").write_text("extends: ../base.yaml\nname: child\ndiscriminator: {width: 16}\n")
    child, base = load_profile(tmp_path / "sub" / "child.yaml"), load_profile(tmp_path / "base.yaml")
    assert child.name == "child" and child.tile_size_px == 64
    assert child.discriminator == dataclasses.replace(base.discriminator, width=16)
    (tmp_path / "base.yaml").write_text("extends: sub/child.yaml\nname: base\n")
    with pytest.raises(StreetlibError, match="leads back to itself"):
        load_profile(tmp_path / "sub" / "child.yaml")


def _two_levels(g: torch.nn.Module) -> tuple[torch.Tensor, torch.Tensor]:
    """G's output for one F_s pattern shifted by -0.5 and by +0.5 over the whole tile, same dropout masks.

    The pattern gives every layer some spatial variance: on an exactly uniform input, instance
    norm divides float rounding noise by sqrt(eps) and would compare noise with noise.
    """
    pattern = 0.3 * torch.rand(1, 3, 8, 8, generator=torch.Generator().manual_seed(1))
    out = []
    for level in (-0.5, 0.5):
        with torch.no_grad(), g.sampling(0.5, "all", torch.Generator().manual_seed(0)):
            out.append(g(pattern + level))
    return out[0], out[1]


@pytest.mark.parametrize("norm", ["instance", "batch"])
def test_spade_generator_draws_differently_when_a_uniform_condition_changes(norm):
    # the same ground under two uniform conditions (say all water vs all dense housing)
    options = dataclasses.replace(TINY_G, down_blocks=1, conditioning="spade", condition_channels=8, norm=norm)
    torch.manual_seed(0)
    a, b = _two_levels(_lively(define_generator(3, options, 64)).eval())
    assert (a - b).abs().mean() > 1e-2


def test_instance_norm_without_spade_cannot_tell_uniform_conditions_apart():
    # why the SPADE option exists: the first instance norm subtracts a level shared by the whole tile
    options = dataclasses.replace(TINY_G, down_blocks=1, norm="instance")
    torch.manual_seed(0)
    a, b = _two_levels(_lively(define_generator(3, options, 64)).eval())
    torch.testing.assert_close(a, b, rtol=0, atol=1e-4)


def test_spade_starts_as_the_plain_normalisation():
    from streetlib.nn.blocks import SPADE

    options = dataclasses.replace(TINY_G, down_blocks=1, conditioning="spade", condition_channels=8)
    g = define_generator(3, options, 64)
    layers = [m for m in g.modules() if isinstance(m, SPADE)]
    assert len(layers) == 2 * options.res_blocks + 4  # two per residual block, one per upsampling block
    assert all(not m.modulation.weight.any() and not m.modulation.bias.any() for m in layers)
    with pytest.raises(StreetlibError, match="conditioning must be"):
        define_generator(3, dataclasses.replace(options, conditioning="film"), 64)


@pytest.mark.parametrize("padding, uniform", [("zeros", False), ("reflect", True)])
def test_the_encoder_s_last_padding_decides_whether_a_uniform_tile_has_a_border_frame(padding, uniform):
    # zeros (as the shipped model was trained) marks the border cells of F_s; reflect keeps them like the rest
    torch.manual_seed(0)
    ae = _lively(define_autoencoder(3, dataclasses.replace(TINY_AE, output_padding=padding), 64)).eval()
    with torch.no_grad():
        features = ae.encoder(torch.full((1, 3, 64, 64), 0.3))
    spread = (features - features[..., 4:5, 4:5]).abs().amax().item()
    assert (spread < 1e-5) == uniform, spread


@pytest.mark.parametrize("padding, uniform", [("zeros", False), ("reflect", True)])
def test_the_discriminator_head_s_padding_decides_whether_it_sees_where_a_tile_ends(padding, uniform):
    # zeros (as the shipped model was trained) scores a uniform tile's border cells apart from the rest
    torch.manual_seed(0)
    options = dataclasses.replace(TINY_D, scores="position", dropout=0.0, head_padding=padding)
    d = _lively(define_discriminator(3, options, 64)).eval()
    with torch.no_grad():
        scores = d(torch.full((1, 1, 64, 64), 0.5), torch.full((1, 3, 8, 8), 0.3))
    spread = (scores - scores[..., 3:4, 3:4]).abs().amax().item()
    assert (spread < 1e-5) == uniform, spread
