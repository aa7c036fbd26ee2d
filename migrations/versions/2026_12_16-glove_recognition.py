"""glove recognition: per-subject calibration postures, the stream id of a demonstration

Revision ID: a5be65a8454f
Revises: 36d13b9daea4
Create Date: 2026-12-16 09:30:01.575355
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op


revision = 'a5be65a8454f'
down_revision = '36d13b9daea4'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table('subject_postures',
    sa.Column('subject', sa.String(length=128), nullable=False),
    sa.Column('grasp_id', sa.Integer(), nullable=False),
    sa.Column('angles', sa.Text(), nullable=False),
    sa.Column('frames', sa.Integer(), nullable=False),
    sa.Column('stream_id', sa.String(length=128), nullable=False),
    sa.Column('calibrated_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('token_id', sa.Integer(), nullable=True),
    sa.ForeignKeyConstraint(['grasp_id'], ['grasps.id'], name=op.f('fk_subject_postures_grasp_id_grasps')),
    sa.ForeignKeyConstraint(['token_id'], ['api_tokens.id'], name=op.f('fk_subject_postures_token_id_api_tokens')),
    sa.PrimaryKeyConstraint('subject', 'grasp_id', name=op.f('pk_subject_postures'))
    )
    with op.batch_alter_table('demonstrations', schema=None) as batch_op:
        batch_op.add_column(sa.Column('stream_id', sa.String(length=128), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('demonstrations', schema=None) as batch_op:
        batch_op.drop_column('stream_id')

    op.drop_table('subject_postures')
