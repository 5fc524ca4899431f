"""Regenerate the pedal subsystem's committed files from code:

    python -m isle_academy_ros.pedals.make_assets [REPO_ROOT]

writes ``sounds/click.wav`` (:mod:`.click_sound`) and ``docs/minimap.png`` (the
mini-map of :func:`.minimap.documented_example` with the default style and the layout
in ``config/pedals.yaml``). Both are deterministic; test/pedals checks they are current.
"""
from __future__ import annotations

import sys
from pathlib import Path

from isle_academy_ros.pedals.click_sound import write_click_wav
from isle_academy_ros.pedals.layout import load_pedal_layout
from isle_academy_ros.pedals.minimap import Minimap, documented_example, encode_png

__all__ = ['minimap_png', 'main']


def minimap_png(layout_path: str | Path) -> bytes:
    """The PNG bytes of docs/minimap.png for the layout at ``layout_path``."""
    layout = load_pedal_layout(layout_path)
    return encode_png(Minimap(layout).render(*documented_example(layout)))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0]) if args else Path.cwd()
    wav = write_click_wav(root / 'sounds' / 'click.wav')
    png = root / 'docs' / 'minimap.png'
    png.write_bytes(minimap_png(root / 'config' / 'pedals.yaml'))
    print(f'{wav}\n{png}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
