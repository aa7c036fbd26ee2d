"""grasp attributes, object parts, intermediate grasps

Revision ID: f0bef337f207
Revises: a5be65a8454f
Create Date: 2026-12-16 09:27:32.886034

The grasps of an existing lab get the object shape, aperture and palm contact of
seed_data/grasps.csv (copied below, as of this revision). Its objects get no parts (each is then
held as one piece) and its derived classes no intermediate grasps until `inhand db reseed`
brings the reviewed facts.
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op


revision = 'f0bef337f207'
down_revision = 'a5be65a8454f'
branch_labels = None
depends_on = None

#: grasp id: (object_shape, aperture, palm_contact), from seed_data/grasps.csv.
GRASP_ATTRIBUTES = {
    1: ("cylinder", "large", True), 2: ("cylinder", "small", True),
    3: ("cylinder", "medium", True), 4: ("cylinder", "medium", True),
    5: ("cylinder", "small", True), 6: ("cylinder", "medium", False),
    7: ("cylinder", "small", False), 8: ("cylinder", "small", False),
    9: ("flat", "small", False), 10: ("disk", "large", True), 11: ("sphere", "large", True),
    12: ("disk", "medium", False), 13: ("sphere", "medium", False),
    14: ("sphere", "small", False), 15: ("cylinder", "small", False),
    16: ("flat", "tiny", False), 17: ("cylinder", "small", True),
    18: ("flat", "medium", False), 19: ("loop", "small", False),
    20: ("cylinder", "tiny", False), 21: ("cylinder", "tiny", False),
    22: ("flat", "tiny", False), 23: ("cylinder", "tiny", False),
    24: ("cylinder", "tiny", False), 25: ("cylinder", "small", False),
    26: ("sphere", "medium", False), 27: ("sphere", "medium", False),
    28: ("sphere", "small", False), 29: ("cylinder", "tiny", False),
    30: ("flat", "large", True), 31: ("cylinder", "medium", False),
    32: ("cylinder", "tiny", False), 33: ("sphere", "small", False),
}


def upgrade() -> None:
    op.create_table('object_parts',
    sa.Column('object_id', sa.String(length=32), nullable=False),
    sa.Column('part', sa.String(length=32), nullable=False),
    sa.Column('grasp_id', sa.Integer(), nullable=False),
    sa.ForeignKeyConstraint(['grasp_id'], ['grasps.id'], name=op.f('fk_object_parts_grasp_id_grasps')),
    sa.ForeignKeyConstraint(['object_id'], ['objects.id'], name=op.f('fk_object_parts_object_id_objects')),
    sa.PrimaryKeyConstraint('object_id', 'part', 'grasp_id', name=op.f('pk_object_parts'))
    )
    with op.batch_alter_table('grasps', schema=None) as batch_op:
        batch_op.add_column(sa.Column('object_shape', sa.String(length=16), nullable=False,
                                      server_default='cylinder'))
        batch_op.add_column(sa.Column('aperture', sa.String(length=16), nullable=False,
                                      server_default='medium'))
        batch_op.add_column(sa.Column('palm_contact', sa.Boolean(), nullable=False,
                                      server_default=sa.false()))

    with op.batch_alter_table('transition_classes', schema=None) as batch_op:
        batch_op.add_column(sa.Column('intermediates', sa.Text(), nullable=False,
                                      server_default=''))

    grasps = sa.table('grasps', sa.column('id', sa.Integer()),
                      sa.column('object_shape', sa.String()), sa.column('aperture', sa.String()),
                      sa.column('palm_contact', sa.Boolean()))
    for grasp_id, (shape, aperture, palm) in GRASP_ATTRIBUTES.items():
        op.execute(grasps.update().where(grasps.c.id == grasp_id).values(
            object_shape=shape, aperture=aperture, palm_contact=palm))


def downgrade() -> None:
    with op.batch_alter_table('transition_classes', schema=None) as batch_op:
        batch_op.drop_column('intermediates')

    with op.batch_alter_table('grasps', schema=None) as batch_op:
        batch_op.drop_column('palm_contact')
        batch_op.drop_column('aperture')
        batch_op.drop_column('object_shape')

    op.drop_table('object_parts')
