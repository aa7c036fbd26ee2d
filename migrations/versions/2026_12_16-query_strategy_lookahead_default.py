"""the queue's default strategy: expected-plan-change-ahead

Revision ID: 3f8b2c71d9e4
Revises: 64761930b47f
Create Date: 2026-12-16 16:45:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '3f8b2c71d9e4'
down_revision = '64761930b47f'
branch_labels = None
depends_on = None


def upgrade() -> None:
    # Only the default a new row gets (app.model.active.strategies.DEFAULT_QUEUE_STRATEGY): a stored
    # strategy may be the lab's own choice, so it stays.
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.alter_column('query_strategy', existing_type=sa.String(length=32),
                              existing_nullable=False,
                              server_default='expected-plan-change-ahead')


def downgrade() -> None:
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.alter_column('query_strategy', existing_type=sa.String(length=32),
                              existing_nullable=False, server_default='expected-kl-path')
