"""Checks of the PNG files the figures write, without matplotlib."""

from pathlib import Path
import struct

from trajga_ros.viz.common import DPI, FIGURE_SIZES


def png_size(path: Path) -> tuple[int, int]:
    """Read a PNG's (width, height) from its IHDR chunk."""
    header = Path(path).read_bytes()[:24]
    assert header[:8] == b'\x89PNG\r\n\x1a\n', f'{path} is not a PNG'
    return struct.unpack('>II', header[16:24])


def expected_size(kind: str) -> tuple[int, int]:
    """Return the (width, height) in pixels of a figure of ``kind`` at the figures' DPI."""
    width, height = FIGURE_SIZES[kind]
    return round(width * DPI), round(height * DPI)
