"""``admin``: manage portal accounts from the shell (the first instructor or admin).

    admin create-user NAME [--role instructor|admin|trainee] [--display-name TEXT]
                           [--password-stdin] [--db URL]
    admin set-password NAME [--password-stdin] [--db URL]
    admin create-group NAME [--db URL]
    admin add-member GROUP NAME [--db URL]
    admin list-users [--db URL]

Passwords are read from a prompt (twice, not echoed) or, with ``--password-stdin``, the
first line of standard input; never from the command line, so they do not end up in the
shell history or the process list. Exit 0, 1 on a refused change, 2 if the store cannot
be opened.
"""
from __future__ import annotations

import argparse
import getpass
import sys

from isle_academy_ros.store import StoreError

__all__ = ['main', 'read_password']


def read_password(from_stdin: bool, stdin=None) -> str:
    if from_stdin:
        line = (stdin or sys.stdin).readline()
        return line.rstrip('\r\n')
    first = getpass.getpass('password: ')
    if getpass.getpass('again: ') != first:
        raise StoreError('the two passwords differ')
    return first


def main(argv: list[str] | None = None) -> None:
    from isle_academy_ros.store import accounts
    from isle_academy_ros.store.database import default_url, open_store
    parser = argparse.ArgumentParser(prog='admin', description=__doc__.split('\n')[0])
    parser.add_argument('--db', default=None, help='database URL')
    commands = parser.add_subparsers(dest='command', required=True)
    create = commands.add_parser('create-user', help='a new account with a password')
    create.add_argument('name')
    create.add_argument('--role', default='instructor', choices=('trainee', 'instructor',
                                                                 'admin'))
    create.add_argument('--display-name', default='')
    create.add_argument('--password-stdin', action='store_true')
    reset = commands.add_parser('set-password', help='set or reset a password')
    reset.add_argument('name')
    reset.add_argument('--password-stdin', action='store_true')
    group = commands.add_parser('create-group')
    group.add_argument('name')
    member = commands.add_parser('add-member')
    member.add_argument('group')
    member.add_argument('name')
    commands.add_parser('list-users')
    args = parser.parse_args(argv)
    try:
        store = open_store(args.db or default_url())
    except StoreError as err:
        print(f'admin: {err}', file=sys.stderr)
        sys.exit(2)
    try:
        if args.command == 'create-user':
            user = accounts.create_user(store, args.name, args.role,
                                        read_password(args.password_stdin), args.display_name)
            print(f'admin: created {user.role} {user.username}')
        elif args.command == 'set-password':
            accounts.set_password(store, args.name, read_password(args.password_stdin))
            print(f'admin: password of {args.name} set')
        elif args.command == 'create-group':
            print(f'admin: created group {accounts.create_group(store, args.name).name}')
        elif args.command == 'add-member':
            accounts.add_member(store, args.group, args.name)
            print(f'admin: {args.name} is in group {args.group}')
        else:
            for user in accounts.list_users(store):
                print(f'{user.username}\t{user.role}\t'
                      f'{"can log in" if user.can_log_in else "no password"}')
    except StoreError as err:
        print(f'admin: {err}', file=sys.stderr)
        sys.exit(1)
    finally:
        store.close()
    sys.exit(0)


if __name__ == '__main__':
    main()
