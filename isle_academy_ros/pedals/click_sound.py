"""The pedal click a front end plays on each press (``/footpedals/click``): a few
milliseconds of a decaying tone, written as a 16-bit mono WAV with the standard library.

The file shipped in ``share/isle_academy_ros/sounds/click.wav`` is made by
``python -m isle_academy_ros.pedals.make_assets`` and is reproducible byte for byte (no
randomness, no time stamps).
"""
from __future__ import annotations

import math
import struct
import wave
from pathlib import Path

__all__ = ['SAMPLE_RATE_HZ', 'click_samples', 'write_click_wav']

SAMPLE_RATE_HZ = 22050


def click_samples(*, duration_s: float = 0.012, tone_hz: float = 2200.0,
                  decay_s: float = 0.002, peak: float = 0.7,
                  rate_hz: int = SAMPLE_RATE_HZ) -> list[int]:
    """16-bit samples of ``sin(2π f t) · exp(-t / decay_s)`` for ``duration_s``, scaled to
    ``peak`` of full scale, with a 0.5 ms linear attack so the start does not pop."""
    if not (0.0 < duration_s <= 1.0 and tone_hz > 0.0 and decay_s > 0.0 and 0.0 < peak <= 1.0):
        raise ValueError('click: need 0 < duration_s <= 1, tone_hz > 0, decay_s > 0, '
                         f'0 < peak <= 1, got {duration_s}, {tone_hz}, {decay_s}, {peak}')
    attack_s = 0.0005
    samples = []
    for i in range(int(round(duration_s * rate_hz))):
        t = i / rate_hz
        envelope = min(1.0, t / attack_s) * math.exp(-t / decay_s)
        samples.append(int(round(32767 * peak * envelope * math.sin(2 * math.pi * tone_hz * t))))
    return samples


def write_click_wav(path: str | Path, **kwargs) -> Path:
    """Write :func:`click_samples` (same keyword arguments) to ``path`` as a mono 16-bit WAV."""
    path = Path(path)
    rate = kwargs.get('rate_hz', SAMPLE_RATE_HZ)
    samples = click_samples(**kwargs)
    with wave.open(str(path), 'wb') as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(struct.pack(f'<{len(samples)}h', *samples))
    return path

