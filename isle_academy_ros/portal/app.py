"""The portal's web layer (Starlette): routes that check the login, the CSRF token and
the rate limit, call :mod:`isle_academy_ros.store` and render Jinja2 templates.

Sessions are signed cookies (itsdangerous via Starlette's SessionMiddleware): HttpOnly,
SameSite=Strict, Secure when ``https_only``. Every POST carries the session's CSRF token.
Pages of someone the viewer may not see answer 404; pages of a role the viewer lacks
answer 403. No page runs a script; the Content-Security-Policy forbids them.
"""
from __future__ import annotations

import io
import logging
import secrets
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.sessions import SessionMiddleware
from starlette.requests import Request
from starlette.responses import (FileResponse, HTMLResponse, RedirectResponse, Response,
                                 StreamingResponse)
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.templating import Jinja2Templates

from isle_academy_ros.portal.security import (RateLimiter, UnsafePath, csrf_matches,
                                              new_csrf_token, safe_file_in)
from isle_academy_ros.portal.views import (BadFilter, bag_files, curve_svg, embed_report,
                                           parse_day, report_html)
from isle_academy_ros.store import AccessDenied
from isle_academy_ros.store.accounts import (AccountError, add_member, all_groups,
                                             authenticate, create_group, create_user,
                                             get_user_by_id, list_users, set_password)
from isle_academy_ros.store.database import Store
from isle_academy_ros.store.queries import (SessionFilter, count_sessions, group_table,
                                            learning_curves, scenarios_of, session_detail,
                                            sessions_csv, trainee_sessions, visible_groups,
                                            visible_trainees)
from isle_academy_ros.store.schema import ROLES

__all__ = ['PortalConfig', 'create_app', 'SESSION_COOKIE', 'TABLE_ROWS']

log = logging.getLogger('isle_academy_ros.portal')
HERE = Path(__file__).parent
SESSION_COOKIE = 'isle_portal'
#: Sessions listed on a dashboard (newest first; the CSV has all of them).
TABLE_ROWS = 100


@dataclass(frozen=True)
class PortalConfig:
    """``secret_key`` signs the cookies (random per start if empty: logins then end with
    the server); ``login_attempts_per_min`` per client address."""
    store: Store
    secret_key: str = ''
    https_only: bool = False
    session_max_age_s: int = 8 * 3600
    login_attempts_per_min: int = 20
    live: object | None = None
    extra: dict = field(default_factory=dict)


_HEADERS = {
    'Content-Security-Policy': "default-src 'none'; style-src 'self' 'unsafe-inline'; "
                               "img-src 'self' data:; form-action 'self'; "
                               "frame-ancestors 'none'; base-uri 'none'",
    'X-Content-Type-Options': 'nosniff',
    'X-Frame-Options': 'DENY',
    'Referrer-Policy': 'no-referrer',
    'Cache-Control': 'no-store',
}


class _SecurityHeaders:
    """Adds :data:`_HEADERS` to every HTTP response (a plain ASGI middleware)."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope['type'] != 'http':
            return await self.app(scope, receive, send)

        async def sending(message):
            if message['type'] == 'http.response.start':
                headers = list(message.get('headers', []))
                present = {k.lower() for k, _ in headers}
                for name, value in _HEADERS.items():
                    if name.lower().encode() not in present:
                        headers.append((name.lower().encode(), value.encode()))
                message['headers'] = headers
            await send(message)
        await self.app(scope, receive, sending)


def create_app(config: PortalConfig) -> Starlette:
    store = config.store
    templates = Jinja2Templates(directory=str(HERE / 'templates'))
    limiter = RateLimiter(config.login_attempts_per_min, 60.0)

    def csrf_token(request: Request) -> str:
        token = request.session.get('csrf')
        if not token:
            token = request.session['csrf'] = new_csrf_token()
        return token

    def page(request: Request, name: str, context: dict, status_code: int = 200) -> Response:
        context = {'viewer': getattr(request.state, 'viewer', None),
                   'csrf_token': csrf_token(request), **context}
        return templates.TemplateResponse(request, name, context, status_code=status_code)

    def viewer_of(request: Request):
        uid = request.session.get('uid')
        user = get_user_by_id(store, uid) if isinstance(uid, int) else None
        request.state.viewer = user
        return user

    def require(request: Request, *roles: str):
        user = viewer_of(request)
        if user is None:
            raise HTTPException(401, 'log in first')
        if roles and user.role not in roles:
            raise HTTPException(403, 'your role may not open this page')
        return user

    async def checked_form(request: Request):
        form = await request.form()
        if not csrf_matches(request.session.get('csrf'), form.get('csrf_token')):
            log.warning('refused a %s %s without a valid CSRF token', request.method,
                        request.url.path)
            raise HTTPException(403, 'the form is missing its CSRF token or it is wrong; '
                                     'reload the page and try again')
        return form

    def client(request: Request) -> str:
        return request.client.host if request.client else 'unknown'

    async def home(request: Request):
        user = viewer_of(request)
        if user is None:
            return RedirectResponse('/login', 303)
        if user.role == 'trainee':
            return RedirectResponse(f'/trainees/{user.username}', 303)
        if user.role == 'instructor':
            return RedirectResponse('/groups', 303)
        return RedirectResponse('/admin', 303)

    async def login_form(request: Request):
        return page(request, 'login.html', {'error': ''})

    async def login(request: Request):
        form = await checked_form(request)
        username = str(form.get('username', ''))[:64]
        password = str(form.get('password', ''))[:1024]
        allowed, wait_s = limiter.allow(client(request))
        if not allowed:
            log.warning('login rate limit for %s', client(request))
            return page(request, 'login.html', {'error': f'Too many login attempts from here; '
                        f'try again in {wait_s} s.'}, 429)
        result = await run_in_threadpool(authenticate, store, username, password)
        if result.status == 'locked':
            log.warning('login of a locked account %r from %s', username, client(request))
            return page(request, 'login.html', {'error': 'Too many failed logins: this account '
                        f'is locked; try again in {result.retry_after_s} s.'}, 429)
        if result.status != 'ok':
            log.info('login refused for %r from %s', username, client(request))
            return page(request, 'login.html', {'error': 'Wrong user name or password.'}, 401)
        request.session.clear()                 # a new session: no fixation
        request.session.update({'uid': result.user.id, 'csrf': new_csrf_token()})
        log.info('login of %r (%s) from %s', result.user.username, result.user.role,
                 client(request))
        return RedirectResponse('/', 303)

    async def logout(request: Request):
        await checked_form(request)
        request.session.clear()
        return RedirectResponse('/login', 303)

    def session_filter(request: Request) -> SessionFilter:
        q = request.query_params
        return SessionFilter(q.get('scenario', '')[:128], parse_day(q.get('from', ''), 'from'),
                             parse_day(q.get('to', ''), 'to'))

    async def trainee_page(request: Request):
        viewer = require(request)
        username = request.path_params['username']
        try:
            where = session_filter(request)
        except BadFilter as err:
            raise HTTPException(400, str(err)) from err
        try:
            rows = trainee_sessions(store, viewer, username, where, limit=TABLE_ROWS)
            total = count_sessions(store, viewer, username, where)
            curves = learning_curves(store, viewer, username)
            scenarios = scenarios_of(store, viewer, username)
        except AccessDenied as err:
            raise HTTPException(404, 'no such trainee') from err
        q = request.query_params
        return page(request, 'trainee.html', {
            'trainee': username, 'rows': rows, 'count': total, 'scenarios': scenarios,
            'curves': [(c, curve_svg(c)) for c in curves],
            'filter': {'scenario': q.get('scenario', ''), 'from': q.get('from', ''),
                       'to': q.get('to', '')}, 'query': request.url.query})

    async def trainee_csv(request: Request):
        viewer = require(request)
        username = request.path_params['username']
        try:
            rows = trainee_sessions(store, viewer, username, session_filter(request))
        except BadFilter as err:
            raise HTTPException(400, str(err)) from err
        except AccessDenied as err:
            raise HTTPException(404, 'no such trainee') from err
        return Response(sessions_csv(rows), media_type='text/csv; charset=utf-8', headers={
            'Content-Disposition': f'attachment; filename="{username}_sessions.csv"'})

    def detail_of(request: Request):
        viewer = require(request)
        try:
            return session_detail(store, viewer, int(request.path_params['session_id']))
        except AccessDenied as err:
            raise HTTPException(404, 'no such session') from err

    async def session_page_(request: Request):
        detail = detail_of(request)
        record = detail.session
        header = templates.get_template('report_header.html').render(
            viewer=request.state.viewer, csrf_token=csrf_token(request), record=record,
            files=bag_files(record), breakdown=detail.breakdown)
        try:
            report = await run_in_threadpool(report_html, record.bag_path, record.checksum)
        except FileNotFoundError:
            return page(request, 'session_missing.html', {'record': record,
                                                          'breakdown': detail.breakdown})
        return HTMLResponse(embed_report(report, header))

    async def bag_file(request: Request):
        detail = detail_of(request)
        try:
            path = safe_file_in(detail.session.bag_path, request.path_params['name'])
        except UnsafePath as err:
            log.warning('refused bag file %r of session %d', request.path_params['name'],
                        detail.session.id)
            raise HTTPException(400, str(err)) from err
        if not path.is_file():
            raise HTTPException(404, 'no such file in this bag')
        return FileResponse(path, filename=path.name, media_type='application/octet-stream')

    async def bag_zip(request: Request):
        detail = detail_of(request)
        folder = Path(detail.session.bag_path)
        names = [name for name, _ in bag_files(detail.session)]
        if not names:
            raise HTTPException(404, 'the bag is no longer on this server')

        def build() -> bytes:
            buffer = io.BytesIO()
            with zipfile.ZipFile(buffer, 'w', zipfile.ZIP_STORED) as archive:
                for name in names:
                    archive.write(safe_file_in(folder, name), f'{folder.name}/{name}')
            return buffer.getvalue()
        data = await run_in_threadpool(build)
        return StreamingResponse(iter([data]), media_type='application/zip', headers={
            'Content-Disposition': f'attachment; filename="{folder.name}.zip"'})

    async def trainees_page(request: Request):
        viewer = require(request, 'instructor', 'admin')
        return page(request, 'trainees.html', {'trainees': visible_trainees(store, viewer)})

    async def groups_page(request: Request):
        viewer = require(request, 'instructor', 'admin')
        return page(request, 'groups.html', {'groups': visible_groups(store, viewer)})

    async def group_page(request: Request):
        viewer = require(request, 'instructor', 'admin')
        try:
            table = group_table(store, viewer, int(request.path_params['group_id']))
        except AccessDenied as err:
            raise HTTPException(404, 'no such group') from err
        live = config.live.snapshot() if config.live is not None else None
        return page(request, 'group.html', {'table': table, 'live': live})

    async def admin_page(request: Request, message: str = '', error: str = '',
                         status_code: int = 200):
        require(request, 'admin')
        search = request.query_params.get('q', '')[:64]
        return page(request, 'admin.html', {
            'users': list_users(store, search), 'groups': all_groups(store), 'q': search,
            'roles': ROLES, 'message': message, 'error': error}, status_code)

    async def admin_action(request: Request):
        require(request, 'admin')
        form = await checked_form(request)
        action = request.path_params['action']
        value = {k: str(form.get(k, '')) for k in ('username', 'role', 'password',
                                                    'display_name', 'group')}
        try:
            if action == 'users':
                await run_in_threadpool(create_user, store, value['username'], value['role'],
                                        value['password'] or None, value['display_name'])
                message = f'account {value["username"]} created'
            elif action == 'password':
                await run_in_threadpool(set_password, store, value['username'],
                                        value['password'])
                message = f'password of {value["username"]} set'
            elif action == 'groups':
                create_group(store, value['group'])
                message = f'group {value["group"]} created'
            elif action == 'members':
                add_member(store, value['group'], value['username'])
                message = f'{value["username"]} is in group {value["group"]}'
            else:
                raise HTTPException(404, 'no such action')
        except AccountError as err:
            return await admin_page(request, error=str(err), status_code=400)
        log.info('admin %s: %s', request.state.viewer.username, message)
        return await admin_page(request, message=message)

    async def live_page(request: Request):
        require(request, 'instructor', 'admin')
        live = config.live.snapshot() if config.live is not None else None
        return page(request, 'live.html', {'live': live})

    async def error_page(request: Request, exc: HTTPException):
        if exc.status_code == 401:
            return RedirectResponse('/login', 303)
        viewer = getattr(request.state, 'viewer', None)
        context = {'viewer': viewer, 'csrf_token': csrf_token(request),
                   'status': exc.status_code, 'detail': exc.detail}
        return templates.TemplateResponse(request, 'error.html', context,
                                          status_code=exc.status_code)

    routes = [
        Route('/', home),
        Route('/login', login_form, methods=['GET']),
        Route('/login', login, methods=['POST']),
        Route('/logout', logout, methods=['POST']),
        Route('/trainees', trainees_page),
        Route('/trainees/{username}', trainee_page),
        Route('/trainees/{username}/sessions.csv', trainee_csv),
        Route('/sessions/{session_id:int}', session_page_),
        Route('/sessions/{session_id:int}/bag.zip', bag_zip),
        Route('/sessions/{session_id:int}/files/{name:path}', bag_file),
        Route('/groups', groups_page),
        Route('/groups/{group_id:int}', group_page),
        Route('/live', live_page),
        Route('/admin', admin_page, methods=['GET']),
        Route('/admin/{action}', admin_action, methods=['POST']),
        Mount('/static', StaticFiles(directory=str(HERE / 'static')), name='static'),
    ]
    middleware = [
        Middleware(_SecurityHeaders),
        Middleware(SessionMiddleware, secret_key=config.secret_key or secrets.token_hex(32),
                   session_cookie=SESSION_COOKIE, max_age=config.session_max_age_s,
                   same_site='strict', https_only=config.https_only),
    ]
    return Starlette(routes=routes, middleware=middleware,
                     exception_handlers={HTTPException: error_page})
