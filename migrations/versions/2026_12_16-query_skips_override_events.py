"""query skips (skip with a reason) and the audit of expert override changes

Revision ID: 64761930b47f
Revises: 7c1e5a9d2f40
Create Date: 2026-12-16 12:45:57.039990
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op


revision = '64761930b47f'
down_revision = '7c1e5a9d2f40'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table('query_skips',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('object_id', sa.String(length=32), nullable=False),
    sa.Column('start', sa.Integer(), nullable=False),
    sa.Column('goal', sa.Integer(), nullable=False),
    sa.Column('subject', sa.String(length=128), nullable=False),
    sa.Column('reason', sa.String(length=32), nullable=False),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.Column('operator', sa.String(length=128), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('token_id', sa.Integer(), nullable=True),
    sa.ForeignKeyConstraint(['goal'], ['grasps.id'], name=op.f('fk_query_skips_goal_grasps')),
    sa.ForeignKeyConstraint(['object_id'], ['objects.id'], name=op.f('fk_query_skips_object_id_objects')),
    sa.ForeignKeyConstraint(['start'], ['grasps.id'], name=op.f('fk_query_skips_start_grasps')),
    sa.ForeignKeyConstraint(['token_id'], ['api_tokens.id'], name=op.f('fk_query_skips_token_id_api_tokens')),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_query_skips'))
    )
    with op.batch_alter_table('query_skips', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_query_skips_created_at'), ['created_at'], unique=False)
        batch_op.create_index(batch_op.f('ix_query_skips_object_id'), ['object_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_query_skips_subject'), ['subject'], unique=False)

    op.create_table('transition_override_events',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('token_id', sa.Integer(), nullable=True),
    sa.Column('scope', sa.String(length=32), nullable=False),
    sa.Column('from_grasp', sa.Integer(), nullable=False),
    sa.Column('to_grasp', sa.Integer(), nullable=False),
    sa.Column('change', sa.String(length=8), nullable=False),
    sa.Column('class_before', sa.String(length=16), nullable=True),
    sa.Column('class_after', sa.String(length=16), nullable=True),
    sa.Column('reason', sa.Text(), nullable=False),
    sa.ForeignKeyConstraint(['from_grasp'], ['grasps.id'], name=op.f('fk_transition_override_events_from_grasp_grasps')),
    sa.ForeignKeyConstraint(['to_grasp'], ['grasps.id'], name=op.f('fk_transition_override_events_to_grasp_grasps')),
    sa.ForeignKeyConstraint(['token_id'], ['api_tokens.id'], name=op.f('fk_transition_override_events_token_id_api_tokens')),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_transition_override_events'))
    )
    with op.batch_alter_table('transition_override_events', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_transition_override_events_created_at'), ['created_at'], unique=False)



def downgrade() -> None:
    with op.batch_alter_table('transition_override_events', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_transition_override_events_created_at'))

    op.drop_table('transition_override_events')
    with op.batch_alter_table('query_skips', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_query_skips_subject'))
        batch_op.drop_index(batch_op.f('ix_query_skips_object_id'))
        batch_op.drop_index(batch_op.f('ix_query_skips_created_at'))

    op.drop_table('query_skips')
