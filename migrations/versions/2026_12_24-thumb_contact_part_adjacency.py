"""thumb contact, finger posture, apertures in mm, part adjacency, transition changes

Revision ID: 9d2e4c6b8a10
Revises: 3f8b2c71d9e4
Create Date: 2026-12-24 14:00:00.000000

The grasps of an existing lab get whether the thumb touches the object, the fingers' posture and
their apertures as ranges in mm, from seed_data/grasps.csv (copied below, as of this revision); the aperture classes
(tiny .. large) they had are no longer read. Its objects get no adjacent parts until
`inhand db reseed` brings the reviewed facts, and its derived classes no words for what each
movement does.
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '9d2e4c6b8a10'
down_revision = '3f8b2c71d9e4'
branch_labels = None
depends_on = None

#: grasp id: aperture in mm, from seed_data/grasps.csv.
APERTURES = {
    1: "70-120", 2: "8-35", 3: "35-70", 4: "30-85", 5: "8-30", 6: "1-60", 7: "1-50", 8: "1-40",
    9: "1-70", 10: "50-130", 11: "50-120", 12: "40-110", 13: "40-100", 14: "2-70", 15: "5-45",
    16: "1-20", 17: "8-30", 18: "5-60", 19: "5-25", 20: "5-15", 21: "5-20", 22: "1-40",
    23: "1-15", 24: "1-12", 25: "1-20", 26: "35-80", 27: "8-70", 28: "20-70", 29: "5-20",
    30: "5-40", 31: "8-40", 32: "5-20", 33: "1-20",
}
#: grasp id: the aperture class it had before this revision, restored by the downgrade.
APERTURE_CLASSES = {
    1: "large", 2: "small", 3: "medium", 4: "medium", 5: "small", 6: "medium", 7: "small",
    8: "small", 9: "small", 10: "large", 11: "large", 12: "medium", 13: "medium", 14: "small",
    15: "small", 16: "tiny", 17: "small", 18: "medium", 19: "small", 20: "tiny", 21: "tiny",
    22: "tiny", 23: "tiny", 24: "tiny", 25: "small", 26: "medium", 27: "medium", 28: "small",
    29: "tiny", 30: "large", 31: "medium", 32: "tiny", 33: "small",
}
#: grasp id: finger posture, from seed_data/grasps.csv.
FINGER_POSTURES = {
    **dict.fromkeys((1, 2, 3, 4, 5, 10, 11, 15, 17, 19, 26, 28, 31), "curled"),
    **dict.fromkeys((6, 7, 8, 9, 12, 13, 14, 27, 33), "pads"),
    24: "tips",
    **dict.fromkeys((18, 22, 30), "extended"),
    **dict.fromkeys((16, 20, 21, 23, 25, 29, 32), "side"),
}
#: The grasps whose thumb does not touch the object (15 Fixed Hook, 23 Adduction Grip).
THUMB_OFF = (15, 23)


def upgrade() -> None:
    op.create_table('part_adjacency',
    sa.Column('object_id', sa.String(length=32), nullable=False),
    sa.Column('part', sa.String(length=32), nullable=False),
    sa.Column('adjacent_part', sa.String(length=32), nullable=False),
    sa.ForeignKeyConstraint(['object_id'], ['objects.id'], name=op.f('fk_part_adjacency_object_id_objects')),
    sa.PrimaryKeyConstraint('object_id', 'part', 'adjacent_part', name=op.f('pk_part_adjacency'))
    )
    with op.batch_alter_table('transition_classes', schema=None) as batch_op:
        batch_op.add_column(sa.Column('changes', sa.Text(), nullable=False, server_default=''))
    with op.batch_alter_table('grasps', schema=None) as batch_op:
        batch_op.add_column(sa.Column('finger_posture', sa.String(length=16), nullable=False,
                                      server_default='curled'))
        batch_op.add_column(sa.Column('thumb_contact', sa.Boolean(), nullable=False,
                                      server_default=sa.true()))
    grasps = sa.table('grasps', sa.column('id', sa.Integer()), sa.column('aperture', sa.String()),
                      sa.column('finger_posture', sa.String()),
                      sa.column('thumb_contact', sa.Boolean()))
    for grasp_id, aperture in APERTURES.items():
        op.execute(grasps.update().where(grasps.c.id == grasp_id).values(
            aperture=aperture, finger_posture=FINGER_POSTURES[grasp_id],
            thumb_contact=grasp_id not in THUMB_OFF))


def downgrade() -> None:
    grasps = sa.table('grasps', sa.column('id', sa.Integer()), sa.column('aperture', sa.String()))
    for grasp_id, aperture in APERTURE_CLASSES.items():
        op.execute(grasps.update().where(grasps.c.id == grasp_id).values(aperture=aperture))
    with op.batch_alter_table('grasps', schema=None) as batch_op:
        batch_op.drop_column('thumb_contact')
        batch_op.drop_column('finger_posture')
    op.drop_table('part_adjacency')
    with op.batch_alter_table('transition_classes', schema=None) as batch_op:
        batch_op.drop_column('changes')
