"""The per-run access token: generated at start, printed with the URL, required for the
page, every static file and the WebSocket."""
from __future__ import annotations

import hmac
import secrets
from urllib.parse import parse_qs, urlsplit

__all__ = ['new_token', 'token_matches', 'token_of_target', 'TOKEN_COOKIE']

#: Cookie set on the page so its scripts and assets can be fetched without the query.
TOKEN_COOKIE = 'isle_console_token'


def new_token() -> str:
    return secrets.token_urlsafe(24)


def token_matches(expected: str, offered: str | None) -> bool:
    return bool(offered) and hmac.compare_digest(expected.encode(), offered.encode())


def token_of_target(target: str, cookie_header: str | None = None) -> str | None:
    """The token offered by a request: ``?token=`` in the target, else the cookie."""
    values = parse_qs(urlsplit(target).query).get('token')
    if values:
        return values[0]
    for part in (cookie_header or '').split(';'):
        name, _, value = part.strip().partition('=')
        if name == TOKEN_COOKIE:
            return value
    return None
