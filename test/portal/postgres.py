"""A throwaway PostgreSQL server for the tests: Debian's ``postgresql`` binaries
(``/usr/lib/postgresql/<major>/bin``), a cluster in a temp dir owned by an ordinary user
(``nobody`` when the tests run as root: PostgreSQL refuses to run as root), listening on a
free port of 127.0.0.1 only, trust authentication for the cluster's own user; stopped and
deleted at the end."""
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

__all__ = ['PostgresServer', 'postgres_bin']


def postgres_bin() -> Path | None:
    found = sorted(Path('/usr/lib/postgresql').glob('*/bin/initdb'),
                   key=lambda p: int(p.parent.parent.name) if p.parent.parent.name.isdigit()
                   else 0)
    return found[-1].parent if found else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class PostgresServer:
    USER = 'portal_test'

    def __init__(self) -> None:
        self.bin = postgres_bin()
        if self.bin is None:
            raise RuntimeError('PostgreSQL is not installed (/usr/lib/postgresql/*/bin/initdb);'
                               ' run `make system-deps` (Debian package postgresql)')
        self.root = Path(tempfile.mkdtemp(prefix='portal_pg_'))
        self.data = self.root / 'data'
        self.port = _free_port()
        self.prefix: list[str] = []
        if os.geteuid() == 0:
            account = pwd.getpwnam('nobody')
            os.chown(self.root, account.pw_uid, account.pw_gid)
            os.chmod(self.root, 0o700)
            self.prefix = ['runuser', '-u', 'nobody', '--']

    def _run(self, *argv: str, timeout: float = 120) -> None:
        result = subprocess.run([*self.prefix, *argv], capture_output=True, text=True,
                                timeout=timeout, cwd=self.root, env={
                                    'PATH': os.environ.get('PATH', ''), 'LC_ALL': 'C.UTF-8',
                                    'HOME': str(self.root)})
        if result.returncode:
            raise RuntimeError(f'{argv[0]} failed ({result.returncode}): '
                               f'{result.stdout}{result.stderr}')

    def start(self) -> 'PostgresServer':
        self._run(str(self.bin / 'initdb'), '-D', str(self.data), '-U', self.USER,
                  '--auth=trust', '-E', 'UTF8', '--no-sync')
        options = (f'-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 '
                   '-c fsync=off -c full_page_writes=off -c max_connections=40')
        self._run(str(self.bin / 'pg_ctl'), '-D', str(self.data), '-o', options,
                  '-l', str(self.root / 'server.log'), '-w', '-t', '60', 'start')
        return self

    def url(self, database: str = 'postgres') -> str:
        return f'postgresql+psycopg://{self.USER}@127.0.0.1:{self.port}/{database}'

    def create_database(self, name: str) -> str:
        import psycopg
        deadline = time.monotonic() + 30
        while True:
            try:
                with psycopg.connect(f'host=127.0.0.1 port={self.port} user={self.USER} '
                                     'dbname=postgres', autocommit=True) as conn:
                    conn.execute(f'CREATE DATABASE "{name}"')
                return self.url(name)
            except psycopg.OperationalError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    def stop(self) -> None:
        try:
            if (self.data / 'postmaster.pid').exists():
                self._run(str(self.bin / 'pg_ctl'), '-D', str(self.data), '-m', 'fast', '-w',
                          'stop')
        finally:
            shutil.rmtree(self.root, ignore_errors=True)
