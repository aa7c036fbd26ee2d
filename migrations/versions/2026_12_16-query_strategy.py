"""query strategy setting

Revision ID: 7c1e5a9d2f40
Revises: 51ae8f83a80f
Create Date: 2026-12-16 13:05:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '7c1e5a9d2f40'
down_revision = '51ae8f83a80f'
branch_labels = None
depends_on = None


def upgrade() -> None:
    # The lab's existing row gets the default strategy (app.model.active.strategies).
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.add_column(sa.Column('query_strategy', sa.String(length=32), nullable=False,
                                      server_default='expected-kl-path'))


def downgrade() -> None:
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.drop_column('query_strategy')
