"""The codecs of the store's arrays, one named function per kind of data.

Every chunk ends with a CRC-32C checksum (Zarr v3's ``crc32c`` codec, last in the
pipeline), so damage on disk is an error when the chunk is read, never other data: a single
flipped bit in a Blosc stream can decode to different values without complaint.
``SGPGRID_CHECKSUMS=off`` leaves the checksum out of new arrays (benchmarks measure its cost
against that; stores written so are still read and verified, without the checksum check).
"""

from __future__ import annotations

import os

import zarr.codecs

# Small record arrays (checkpoints, tables) are written whole even when they hold only the
# fill value, so a missing chunk file there is always damage, never "all zeros".
RECORD_CONFIG = {"write_empty_chunks": True}


def checksums_enabled() -> bool:
    """Whether new arrays get the crc32c codec (``SGPGRID_CHECKSUMS`` is not ``off``)."""
    return os.environ.get("SGPGRID_CHECKSUMS", "on").lower() != "off"


def _with_checksum(*codecs) -> tuple:
    return (*codecs, zarr.codecs.Crc32cCodec()) if checksums_enabled() else tuple(codecs)


def state_codec() -> tuple:
    """Blosc/lz4 without shuffle, for the int8 states.

    Measured on Table 2's grid at n = 31 (sgpgrid 0.4): zstd with bit-shuffle made chunks a
    sixth the size, but its decode (twice per chunk while labelling) and encode cost more
    than all the labelling kernels together; lz4 on a workspace chunk (mostly zeros) is
    memory-speed both ways. An n = 81 store is still only about 1 GB.
    """
    return _with_checksum(zarr.codecs.BloscCodec(cname="lz4", clevel=5, shuffle="noshuffle"))


def label_codec() -> tuple:
    """Blosc/lz4 without shuffle, for component labels (and other wide integer arrays).

    Labels are mostly zeros and runs of one id, so lz4 compresses them well; byte shuffle
    made them 10 % smaller and the labelling 18 % slower (Table 2's grid, n = 31), and zstd
    with bit-shuffle compressed int32 labels five times slower for little gain.
    """
    return _with_checksum(zarr.codecs.BloscCodec(cname="lz4", clevel=5, shuffle="noshuffle"))


def record_codec() -> tuple:
    """No compression (small arrays), but the checksum: checkpoints, roadmaps, projections."""
    return _with_checksum()
