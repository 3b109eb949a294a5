"""Who may talk to the station: loopback binds are open, any other bind needs the token.

The token travels as ``?token=T`` (the link printed at start), an ``Authorization: Bearer T``
header, or the ``stereors_token`` cookie the server sets on the first accepted request (so the
page's images, scripts and downloads carry it without putting it in every URL). Tokens are
compared in constant time (:func:`hmac.compare_digest`), so timing says nothing of how much of
a guess was right.
"""

from __future__ import annotations

import hmac
import ipaddress
import re
import secrets
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs

__all__ = ["COOKIE", "TokenCheck", "generate_token", "is_loopback", "token_needed"]

COOKIE = "stereors_token"
# 32 random bytes, URL-safe base64: 43 characters, far beyond guessing.
_TOKEN_BYTES = 32
# A token longer than this is refused outright (headers are bounded anyway).
_MAX_TOKEN_CHARS = 256
_URL_SAFE = re.compile(r"[A-Za-z0-9._~-]+")


def generate_token() -> str:
    """A fresh random token (``secrets.token_urlsafe``, 256 bits)."""
    return secrets.token_urlsafe(_TOKEN_BYTES)


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and the loopback addresses (127.0.0.0/8, ::1); False for
    ``0.0.0.0``, ``::`` and every other name or address.

    Examples
    --------
    >>> [is_loopback(h) for h in ("127.0.0.1", "localhost", "::1", "0.0.0.0", "192.168.1.5")]
    [True, True, True, False, False]
    """
    if not isinstance(host, str):
        raise TypeError(f"host must be a host name or address (str), got {type(host).__name__}")
    if host.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip().strip("[]")).is_loopback
    except ValueError:
        return False


def token_needed(host: str, token: str | None) -> bool:
    """A bind to ``host`` needs a token unless it is loopback; a token the user gave is always
    required."""
    return token is not None or not is_loopback(host)


def check_token_text(token: str) -> str:
    """``token`` if it is usable (16 to 256 of the URL-safe characters ``A-Z a-z 0-9 - _ . ~``,
    which pass unchanged through a URL, a header and a cookie), else ValueError."""
    if not isinstance(token, str):
        raise TypeError(f"token must be a str, got {type(token).__name__}")
    if not 16 <= len(token) <= _MAX_TOKEN_CHARS or not _URL_SAFE.fullmatch(token):
        raise ValueError(
            f"token must be 16 to {_MAX_TOKEN_CHARS} characters from A-Z a-z 0-9 - _ . ~, got {len(token)} characters"
        )
    return token


class TokenCheck:
    """Accepts a request carrying ``token`` (query, bearer header or cookie); ``token=None``
    accepts every request."""

    def __init__(self, token: str | None) -> None:
        self._token = None if token is None else check_token_text(token).encode()

    @property
    def required(self) -> bool:
        return self._token is not None

    def _matches(self, candidate: str) -> bool:
        assert self._token is not None
        if not candidate or len(candidate) > _MAX_TOKEN_CHARS:
            return False
        return hmac.compare_digest(candidate.encode("utf-8", "replace"), self._token)

    def candidates(self, query_string: bytes, headers: dict[str, str]) -> list[str]:
        """The tokens a request offers, in the order they are tried."""
        found: list[str] = []
        if query_string:
            found += parse_qs(query_string.decode("latin-1"), max_num_fields=20).get("token", [])[:1]
        auth = headers.get("authorization", "")
        if auth[:7].lower() == "bearer ":
            found.append(auth[7:].strip())
        if "cookie" in headers:
            jar = SimpleCookie()
            try:
                jar.load(headers["cookie"])
            except CookieError:  # a malformed cookie header offers no token
                jar = SimpleCookie()
            if COOKIE in jar:
                found.append(jar[COOKIE].value)
        return found

    def accepts(self, query_string: bytes, headers: dict[str, str]) -> tuple[bool, bool]:
        """(accepted, came_by_query): the second says the cookie should be set in the reply."""
        if self._token is None:
            return True, False
        offered = self.candidates(query_string, headers)
        has_query = bool(query_string) and b"token=" in query_string
        for k, c in enumerate(offered):
            if self._matches(c):
                return True, has_query and k == 0
        return False, False
