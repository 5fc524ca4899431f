"""portal: the training centre's web portal (Starlette, server-rendered Jinja2 pages,
no JavaScript). ``security`` holds CSRF tokens, the login rate limit and path checks,
``views`` turns store records into what the pages show, ``app`` is the thin web layer,
``portal_cli`` / ``admin_cli`` the ``portal`` and ``admin`` commands. Data and access
rules live in :mod:`isle_academy_ros.store`."""

__all__ = ['create_app', 'PortalConfig']


def __getattr__(name):
    if name in __all__:
        from isle_academy_ros.portal import app
        return getattr(app, name)
    raise AttributeError(name)
