"""robot executions

Revision ID: 36d13b9daea4
Revises: c880ad703b2f
Create Date: 2026-12-13 20:48:57.114103
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op


revision = '36d13b9daea4'
down_revision = 'c880ad703b2f'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table('executions',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('object_id', sa.String(length=32), nullable=False),
    sa.Column('from_grasp', sa.Integer(), nullable=False),
    sa.Column('to_grasp', sa.Integer(), nullable=False),
    sa.Column('success', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('token_id', sa.Integer(), nullable=True),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.CheckConstraint('from_grasp <> to_grasp', name=op.f('ck_executions_moves')),
    sa.ForeignKeyConstraint(['from_grasp'], ['grasps.id'], name=op.f('fk_executions_from_grasp_grasps')),
    sa.ForeignKeyConstraint(['object_id'], ['objects.id'], name=op.f('fk_executions_object_id_objects')),
    sa.ForeignKeyConstraint(['to_grasp'], ['grasps.id'], name=op.f('fk_executions_to_grasp_grasps')),
    sa.ForeignKeyConstraint(['token_id'], ['api_tokens.id'], name=op.f('fk_executions_token_id_api_tokens')),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_executions'))
    )
    with op.batch_alter_table('executions', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_executions_object_id'), ['object_id'], unique=False)

    # The lab's existing row gets the default Beta prior strength (app.model.robot).
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.add_column(sa.Column('robot_prior_strength', sa.Float(), nullable=False,
                                      server_default='10.0'))


def downgrade() -> None:
    with op.batch_alter_table('hyperparameters', schema=None) as batch_op:
        batch_op.drop_column('robot_prior_strength')

    with op.batch_alter_table('executions', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_executions_object_id'))

    op.drop_table('executions')
