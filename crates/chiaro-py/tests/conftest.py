"""Shared fixtures: the repository root, the `chiaro` CLI binary, a PNG reader."""

import os
import pathlib
import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def read_png(path):
    """Decodes an 8-bit, non-interlaced RGB/RGBA/gray PNG (what the CLI writes) to (H, W, C) uint8."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    width, height, depth, color_type, _, _, interlace = header
    assert depth == 8 and interlace == 0, f"{path}: only 8-bit non-interlaced PNGs are read here"
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[color_type]
    stride = width * channels
    raw = zlib.decompress(idat)
    prev = bytearray(stride)
    rows = []
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        if f == 1:  # Sub: a running sum per channel.
            a = np.frombuffer(bytes(line), np.uint8).reshape(width, channels).astype(np.int64)
            line = bytearray((np.cumsum(a, axis=0) & 0xFF).astype(np.uint8).tobytes())
        elif f == 2:  # Up
            line = bytearray(((np.frombuffer(bytes(line), np.uint8).astype(np.int32) + np.frombuffer(bytes(prev), np.uint8)) & 0xFF).astype(np.uint8).tobytes())
        elif f in (3, 4):  # Average, Paeth: sequential in x.
            for x in range(stride):
                a = line[x - channels] if x >= channels else 0
                b = prev[x]
                if f == 3:
                    p = (a + b) >> 1
                else:
                    c = prev[x - channels] if x >= channels else 0
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + p) & 0xFF
        elif f != 0:
            raise ValueError(f"{path}: bad PNG filter {f}")
        rows.append(bytes(line))
        prev = line
    return np.frombuffer(b"".join(rows), np.uint8).reshape(height, width, channels)


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def chiaro_bin():
    """The CLI: $CHIARO_BIN, else target/release/chiaro, else built with cargo."""
    env = os.environ.get("CHIARO_BIN")
    if env:
        return env
    built = ROOT / "target" / "release" / "chiaro"
    if not built.exists():
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.skip("no chiaro binary (set CHIARO_BIN or build with cargo build --release -p chiaro-cli)")
        subprocess.run([cargo, "build", "--release", "--locked", "-p", "chiaro-cli"], cwd=ROOT, check=True)
    return str(built)


@pytest.fixture
def cli_render(chiaro_bin, tmp_path):
    """Renders a scene with the CLI and returns its PNG as (H, W, C) uint8."""

    def run(scene, *args):
        out = tmp_path / "cli.png"
        subprocess.run([chiaro_bin, "render", str(scene), "-o", str(out), *args], check=True, capture_output=True)
        return read_png(out)

    return run
