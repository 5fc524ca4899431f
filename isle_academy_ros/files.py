"""Writing a file so that a reader (or a crash) never sees half of it."""
from __future__ import annotations

import os
import secrets
from pathlib import Path

__all__ = ['write_atomically']


def write_atomically(path: str | Path, data: str | bytes, mode: int = 0o644,
                     exclusive: bool = False) -> None:
    """Replace ``path`` with ``data`` (text is written as UTF-8) in one step: the data goes
    to a sibling ``<name>.<random>.partial`` first (a new file of this writer's own, so two
    writers at once never write into one; created with permissions ``mode``, so a secret is
    never readable by others, not even for a moment), which is then renamed over ``path``.
    A reader that polls for ``path`` sees no file or the whole file, never an empty or half
    one; a process stopped halfway (Ctrl-C, a kill, a full disk) leaves the previous file
    as it was. With ``exclusive`` an existing ``path`` is kept and FileExistsError raised
    (the partial file is hard-linked to ``path``, which fails when it exists, instead of
    renamed over it). OSError as the file system raises it; the partial file is removed
    then."""
    path = Path(path)
    partial = path.with_name(f'{path.name}.{secrets.token_hex(4)}.partial')
    payload = data.encode('utf-8') if isinstance(data, str) else data
    fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)   # ours alone
    try:
        with os.fdopen(fd, 'wb') as out:
            out.write(payload)
        if exclusive:
            os.link(partial, path)
            partial.unlink()
        else:
            os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
