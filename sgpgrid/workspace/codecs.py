"""The compression codecs of the store's arrays, one named function per kind of data."""

from __future__ import annotations

import zarr.codecs


def state_codec():
    """Blosc/zstd with bit-shuffle: int8 states of +-1/0 compress very well with it."""
    return zarr.codecs.BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle")


def label_codec():
    """Blosc/lz4 with byte shuffle, for component labels (and other wide integer arrays).

    Labels are mostly zeros and runs of one id, so lz4 compresses them well; zstd with
    bit-shuffle compressed int32 labels five times slower here for little gain.
    """
    return zarr.codecs.BloscCodec(cname="lz4", clevel=5, shuffle="shuffle")
