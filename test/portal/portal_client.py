"""A Starlette TestClient with the portal's login steps (CSRF token from the form)."""
import re

CSRF = re.compile(r'name="csrf_token" value="([^"]+)"')


def csrf_of(html: str) -> str:
    match = CSRF.search(html)
    assert match, 'no CSRF token in the page'
    return match.group(1)


class PortalClient:
    """A Starlette TestClient with login helpers."""

    def __init__(self, client) -> None:
        self.http = client

    def token(self, path='/login') -> str:
        return csrf_of(self.http.get(path).text)

    def login(self, username, password=None):
        from populate import PASSWORD
        return self.http.post('/login', data={
            'username': username, 'password': PASSWORD if password is None else password,
            'csrf_token': self.token()}, follow_redirects=False)
