"""``streetlib synthesize [--model NAME | --checkpoint C] (--tile ID [--data DIR] | --conditions FILE) -n 8 --out DIR``.

Without ``--model`` or ``--checkpoint`` it samples the shipped model (``world``).

Writes, per sample, ``<stem>_sample_NN.tif`` (uint8 GeoTIFF with the
condition tile's transform and CRS) and ``.png``, plus ``<stem>_samples.png``
(+ .pdf), all samples over the land-use colours; prints the mean pairwise
pixel disagreement of the samples.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("synthesize", help="street rasters from conditions with a trained cGAN")
    model = parser.add_mutually_exclusive_group()
    model.add_argument("--checkpoint", help="cGAN checkpoint, e.g. runs/sample/cgan/last.pt (default: the shipped model)")
    model.add_argument("--model", help="a shipped model by name (default: world)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--tile", help="tile id in --data (default dataset: the checkpoint profile's)")
    source.add_argument("--conditions", help="3-band GeoTIFF (elevation, population, land use) or a dataset dir")
    parser.add_argument("--data", help="dataset directory for --tile")
    parser.add_argument("-n", type=int, default=8, help="number of samples (default 8)")
    parser.add_argument("--dropout", type=float, default=None,
                        help="test-time dropout rate (default: the rate G was trained with; the paper samples at 0.95)")
    parser.add_argument("--where", default="all",
                        help="dropout blocks: all, structure, texture, or comma-separated names (res0,up1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--street-share", type=float, default=None,
                        help="share of the tile's pixels that should be street, 0..1, for a model trained with "
                             "generator.street_share_input such as the shipped one (default: as much as the conditions say)")
    parser.add_argument("--device", choices=["auto", "cpu", "cuda"], default="cpu")
    parser.add_argument("--out", required=True, help="output directory")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from streetlib.design import check_street_share
    from streetlib.plot import plot_samples, save_figure
    from streetlib.synthesize import load_synthesizer, pairwise_disagreement, read_conditions, write_samples
    from streetlib.tileset import read_tile

    synth = load_synthesizer(args.checkpoint or args.model, device=args.device)
    check_street_share(synth, args.street_share)
    if args.tile:
        data = args.data or synth.profile.data
        tile = read_tile(data, args.tile)
    else:
        tile = read_conditions(args.conditions, args.tile)
    where = args.where if args.where in ("all", "structure", "texture", "none") else args.where.split(",")
    samples = synth.sample(tile, n=args.n, dropout=args.dropout, where=where, seed=args.seed,
                           street_share=args.street_share)
    written = write_samples(samples, args.out, stem=tile.id, transform=tile.transform, crs=tile.crs)
    fig = plot_samples(samples, tile.landuse, title=f"{tile.id}: dropout {synth.dropout_rate(args.dropout):g} in {args.where}")
    written += save_figure(fig, f"{args.out}/{tile.id}_samples.png")
    plt.close(fig)
    spread = f", pairwise disagreement {pairwise_disagreement(samples):.4f}" if len(samples) > 1 else ""
    print(f"{len(samples)} samples of {tile.id}{spread} -> {args.out} ({len(written)} files)")
    return 0
