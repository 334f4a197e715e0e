#!/usr/bin/env python3
"""Writes the image fixtures of tests/io/test_image_io.cpp with a minimal PNG
encoder (zlib + struct only), independent of the OpenCV code under test.
Run from this folder; the outputs are committed."""
import struct
import zlib


def png(path, width, height, bit_depth, color_type, rows):
    """rows: list of bytes, one per image row, already packed (big-endian for 16-bit)."""
    def chunk(tag, data):
        return struct.pack('>I', len(data)) + tag + data + struct.pack('>I', zlib.crc32(tag + data) & 0xffffffff)
    raw = b''.join(b'\x00' + r for r in rows)  # filter type 0 (None) per row
    ihdr = struct.pack('>IIBBBBB', width, height, bit_depth, color_type, 0, 0, 0)
    data = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', ihdr) + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b'')
    with open(path, 'wb') as f:
        f.write(data)
    return data


# depth16_4x3.png: 16-bit gray, value(u, v) = 1000 * v + 100 * u, except (0, 0) = 0
# (invalid) and (3, 2) = 65535 (the largest 16-bit value).
vals = [[0 if (u, v) == (0, 0) else 65535 if (u, v) == (3, 2) else 1000 * v + 100 * u for u in range(4)] for v in range(3)]
depth = png('depth16_4x3.png', 4, 3, 16, 0, [b''.join(struct.pack('>H', x) for x in row) for row in vals])

# rgb8_2x2.png: 8-bit RGB, pixels red, green / blue, white.
px = [[(255, 0, 0), (0, 255, 0)], [(0, 0, 255), (255, 255, 255)]]
png('rgb8_2x2.png', 2, 2, 8, 2, [bytes(c for p in row for c in p) for row in px])

# gray8_3x2.png: 8-bit gray, value(u, v) = 10 * u + 100 * v.
png('gray8_3x2.png', 3, 2, 8, 0, [bytes(10 * u + 100 * v for u in range(3)) for v in range(2)])

# mask_3x2.png: 8-bit gray with values 0, 1, 0 / 7, 0, 255: nonzero means inside.
png('mask_3x2.png', 3, 2, 8, 0, [bytes([0, 1, 0]), bytes([7, 0, 255])])

# Malformed: a PNG cut inside its IDAT chunk, an empty file, a text file named .png.
with open('truncated.png', 'wb') as f:
    f.write(depth[:45])
open('empty.png', 'wb').close()
with open('not_an_image.png', 'w') as f:
    f.write('this is a text file, not a PNG\n')
