#!/usr/bin/env python3
"""Writes the bundled ECD sample `moving_gratings/`: two sinusoidal gratings drifting across a
160x120 sensor for 0.25 s, with events from an ideal sensor model (log intensity, contrast
threshold C = 0.25, crossing times interpolated between 0.5 ms samples, no noise).

Standard library only, so it runs anywhere; the engine's own simulator (`e2egs simulate`) is
the tool for real test scenes. Rerun to regenerate: python3 make_moving_gratings.py
"""
import math
import os
import struct
import zlib

W, H = 160, 120
DURATION = 0.25
STEP = 0.0005
C = 0.25
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "moving_gratings")


def intensity(x, y, t):
    a = math.sin(2 * math.pi * (x - 60.0 * t) / 40.0)
    b = math.sin(2 * math.pi * (0.6 * x + 0.8 * y + 45.0 * t) / 28.0)
    return 0.5 + 0.2 * a + 0.15 * b


def write_png(path, rows):
    raw = b"".join(b"\x00" + bytes(r) for r in rows)

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def main():
    os.makedirs(os.path.join(OUT, "images"), exist_ok=True)
    events = []
    steps = int(round(DURATION / STEP))
    for y in range(H):
        for x in range(W):
            reference = math.log(intensity(x + 0.5, y + 0.5, 0.0))
            previous = reference
            for k in range(1, steps + 1):
                t = k * STEP
                level = math.log(intensity(x + 0.5, y + 0.5, t))
                # Every crossing of reference +- C between the two samples, in time order.
                while abs(level - reference) >= C:
                    sign = 1 if level > reference else -1
                    target = reference + sign * C
                    frac = (target - previous) / (level - previous)
                    events.append((t - STEP + frac * STEP, x, y, 1 if sign > 0 else 0))
                    reference = target
                previous = level
    events.sort()
    with open(os.path.join(OUT, "events.txt"), "w") as f:
        for t, x, y, p in events:
            f.write(f"{t:.6f} {x} {y} {p}\n")
    frames = []
    for i, t in enumerate((0.0, 0.125, 0.25)):
        name = f"images/frame_{i:04d}.png"
        write_png(os.path.join(OUT, name),
                  [[min(255, int(255 * intensity(x + 0.5, y + 0.5, t))) for x in range(W)] for y in range(H)])
        frames.append(f"{t:.6f} {name}\n")
    with open(os.path.join(OUT, "images.txt"), "w") as f:
        f.writelines(frames)
    with open(os.path.join(OUT, "calib.txt"), "w") as f:
        f.write("150.0 150.0 80.0 60.0 0.0 0.0 0.0 0.0 0.0\n")
    print(f"{len(events)} events")


if __name__ == "__main__":
    main()
