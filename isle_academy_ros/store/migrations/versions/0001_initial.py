"""The first schema: users, groups, memberships, sessions, penalty events.

Revision ID: 0001
Revises:
"""
import sqlalchemy as sa
from alembic import op

revision = '0001'
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        'users',
        sa.Column('id', sa.Integer, primary_key=True),
        sa.Column('username', sa.String(64), nullable=False, unique=True),
        sa.Column('display_name', sa.String(128), nullable=False),
        sa.Column('role', sa.String(16), nullable=False),
        sa.Column('password_hash', sa.String(256), nullable=False),
        sa.Column('failed_logins', sa.Integer, nullable=False),
        sa.Column('locked_until', sa.DateTime, nullable=True),
        sa.Column('created_at', sa.DateTime, nullable=False))
    op.create_table(
        'groups',
        sa.Column('id', sa.Integer, primary_key=True),
        sa.Column('name', sa.String(128), nullable=False, unique=True))
    op.create_table(
        'memberships',
        sa.Column('id', sa.Integer, primary_key=True),
        sa.Column('group_id', sa.Integer, sa.ForeignKey('groups.id', ondelete='CASCADE'),
                  nullable=False, index=True),
        sa.Column('user_id', sa.Integer, sa.ForeignKey('users.id', ondelete='CASCADE'),
                  nullable=False, index=True),
        sa.UniqueConstraint('group_id', 'user_id', name='uq_membership'))
    op.create_table(
        'sessions',
        sa.Column('id', sa.Integer, primary_key=True),
        sa.Column('trainee_id', sa.Integer, sa.ForeignKey('users.id'), nullable=False,
                  index=True),
        sa.Column('name', sa.String(256), nullable=False),
        sa.Column('scenario', sa.String(128), nullable=False, index=True),
        sa.Column('title', sa.String(256), nullable=False),
        sa.Column('started_at', sa.DateTime, nullable=False, index=True),
        sa.Column('ended_at', sa.DateTime, nullable=False),
        sa.Column('state', sa.String(32), nullable=False),
        sa.Column('total', sa.Float, nullable=False),
        sa.Column('breakdown_json', sa.Text, nullable=False),
        sa.Column('live_total', sa.Float, nullable=False),
        sa.Column('live_breakdown_equal', sa.Boolean, nullable=False),
        sa.Column('software_version', sa.String(64), nullable=False),
        sa.Column('bag_path', sa.Text, nullable=False),
        sa.Column('checksum', sa.String(64), nullable=False, unique=True),
        sa.Column('repaired', sa.Boolean, nullable=False),
        sa.Column('ingested_at', sa.DateTime, nullable=False))
    op.create_table(
        'penalty_events',
        sa.Column('id', sa.Integer, primary_key=True),
        sa.Column('session_id', sa.Integer, sa.ForeignKey('sessions.id', ondelete='CASCADE'),
                  nullable=False, index=True),
        sa.Column('elapsed_s', sa.Float, nullable=False),
        sa.Column('penalty', sa.String(64), nullable=False),
        sa.Column('instrument', sa.String(64), nullable=False),
        sa.Column('body', sa.String(128), nullable=False),
        sa.Column('points', sa.Float, nullable=False))


def downgrade() -> None:
    for table in ('penalty_events', 'sessions', 'memberships', 'groups', 'users'):
        op.drop_table(table)
