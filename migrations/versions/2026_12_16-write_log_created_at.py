"""write_log.at becomes created_at, like every other datetime column

Revision ID: 51ae8f83a80f
Revises: f0bef337f207
Create Date: 2026-12-16 09:00:00.000000
"""

from __future__ import annotations

from alembic import op

revision = '51ae8f83a80f'
down_revision = 'f0bef337f207'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('write_log', schema=None) as batch_op:
        batch_op.alter_column('at', new_column_name='created_at')


def downgrade() -> None:
    with op.batch_alter_table('write_log', schema=None) as batch_op:
        batch_op.alter_column('created_at', new_column_name='at')
