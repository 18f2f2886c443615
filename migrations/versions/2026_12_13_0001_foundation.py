"""Foundation: property schema, environments, objects, affordances, actors, actions.

Revision ID: 0001
Revises: (none)
Create Date: 2026-12-13
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0001'
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here, not imported, so that this migration never changes.
JSON_DOCUMENT = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def upgrade() -> None:
    op.create_table('actor',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('kind', sa.String(length=16), nullable=False),
    sa.Column('embodiment', sa.String(length=128), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("kind IN ('human', 'robot')", name=op.f('ck_actor_kind')),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_actor')),
    sa.UniqueConstraint('name', name=op.f('uq_actor_name'))
    )
    op.create_table('affordance',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('roles', JSON_DOCUMENT, nullable=False),
    sa.Column('description', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_affordance')),
    sa.UniqueConstraint('name', name=op.f('uq_affordance_name'))
    )
    op.create_table('environment',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('description', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_environment')),
    sa.UniqueConstraint('name', name=op.f('uq_environment_name'))
    )
    op.create_table('property_category',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('ordinal', sa.Boolean(), nullable=False),
    sa.Column('position', sa.Integer(), nullable=False),
    sa.Column('description', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_property_category')),
    sa.UniqueConstraint('name', name=op.f('uq_property_category_name'))
    )
    op.create_table('object',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('environment_id', sa.Integer(), nullable=False),
    sa.Column('attributes', JSON_DOCUMENT, nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['environment_id'], ['environment.id'], name=op.f('fk_object_environment_id_environment'), ondelete='RESTRICT'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_object')),
    sa.UniqueConstraint('environment_id', 'name', name=op.f('uq_object_environment_id_name'))
    )
    op.create_index(op.f('ix_object_environment_id'), 'object', ['environment_id'], unique=False)

    op.create_table('property_value',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('category_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=128), nullable=False),
    sa.Column('rank', sa.Integer(), nullable=False),
    sa.ForeignKeyConstraint(['category_id'], ['property_category.id'], name=op.f('fk_property_value_category_id_property_category'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_property_value')),
    sa.UniqueConstraint('category_id', 'name', name=op.f('uq_property_value_category_id_name')),
    sa.UniqueConstraint('id', 'category_id', name=op.f('uq_property_value_id_category_id'))
    )
    op.create_index(op.f('ix_property_value_category_id'), 'property_value', ['category_id'], unique=False)

    op.create_table('action',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('external_id', sa.String(length=128), nullable=True),
    sa.Column('affordance_id', sa.Integer(), nullable=False),
    sa.Column('actor_id', sa.Integer(), nullable=False),
    sa.Column('tool_id', sa.Integer(), nullable=False),
    sa.Column('affected_id', sa.Integer(), nullable=True),
    sa.Column('environment_id', sa.Integer(), nullable=False),
    sa.Column('source', sa.String(length=16), nullable=False),
    sa.Column('success', sa.Boolean(), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('ended_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('recorded_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('effects', JSON_DOCUMENT, nullable=False),
    sa.CheckConstraint("source IN ('demonstration', 'experiment')", name=op.f('ck_action_source')),
    sa.CheckConstraint('affected_id IS NULL OR affected_id <> tool_id', name=op.f('ck_action_distinct_objects')),
    sa.ForeignKeyConstraint(['actor_id'], ['actor.id'], name=op.f('fk_action_actor_id_actor'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['affected_id'], ['object.id'], name=op.f('fk_action_affected_id_object'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['affordance_id'], ['affordance.id'], name=op.f('fk_action_affordance_id_affordance'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['environment_id'], ['environment.id'], name=op.f('fk_action_environment_id_environment'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['tool_id'], ['object.id'], name=op.f('fk_action_tool_id_object'), ondelete='RESTRICT'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_action')),
    sa.UniqueConstraint('external_id', name=op.f('uq_action_external_id'))
    )
    op.create_index(op.f('ix_action_actor_id'), 'action', ['actor_id'], unique=False)
    op.create_index(op.f('ix_action_affected_id'), 'action', ['affected_id'], unique=False)
    op.create_index('ix_action_affordance_id_success', 'action', ['affordance_id', 'success'], unique=False)
    op.create_index(op.f('ix_action_environment_id'), 'action', ['environment_id'], unique=False)
    op.create_index(op.f('ix_action_tool_id'), 'action', ['tool_id'], unique=False)

    op.create_table('has_value',
    sa.Column('object_id', sa.Integer(), nullable=False),
    sa.Column('category_id', sa.Integer(), nullable=False),
    sa.Column('property_value_id', sa.Integer(), nullable=False),
    sa.ForeignKeyConstraint(['object_id'], ['object.id'], name=op.f('fk_has_value_object_id_object'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['property_value_id', 'category_id'], ['property_value.id', 'property_value.category_id'], name=op.f('fk_has_value_property_value_id_category_id_property_value'), ondelete='RESTRICT'),
    sa.PrimaryKeyConstraint('object_id', 'category_id', name=op.f('pk_has_value'))
    )
    op.create_index('ix_has_value_property_value_id', 'has_value', ['property_value_id'], unique=False)



def downgrade() -> None:
    op.drop_index('ix_has_value_property_value_id', table_name='has_value')
    op.drop_table('has_value')
    op.drop_index(op.f('ix_action_tool_id'), table_name='action')
    op.drop_index(op.f('ix_action_environment_id'), table_name='action')
    op.drop_index('ix_action_affordance_id_success', table_name='action')
    op.drop_index(op.f('ix_action_affected_id'), table_name='action')
    op.drop_index(op.f('ix_action_actor_id'), table_name='action')
    op.drop_table('action')
    op.drop_index(op.f('ix_property_value_category_id'), table_name='property_value')
    op.drop_table('property_value')
    op.drop_index(op.f('ix_object_environment_id'), table_name='object')
    op.drop_table('object')
    op.drop_table('property_category')
    op.drop_table('environment')
    op.drop_table('affordance')
    op.drop_table('actor')
