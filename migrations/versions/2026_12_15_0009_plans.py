"""Task plans made from learned predictions, their PDDL and their execution trace.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0009'
down_revision: str | None = '0008'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here, not imported, so that this migration never changes.
JSON_DOCUMENT = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def upgrade() -> None:
    op.create_table(
        'plan',
        sa.Column('id', sa.Integer(), nullable=False),
        sa.Column('environment_id', sa.Integer(), nullable=False),
        sa.Column('parent_id', sa.Integer(), nullable=True),
        sa.Column('goal', sa.String(length=32), nullable=False),
        sa.Column('engine', sa.String(length=32), nullable=False),
        sa.Column('trust', sa.Double(), nullable=False),
        sa.Column('status', sa.String(length=16), nullable=False),
        sa.Column('request', JSON_DOCUMENT, nullable=False),
        sa.Column('result', JSON_DOCUMENT, nullable=False),
        sa.Column('domain_pddl', sa.Text(), nullable=False),
        sa.Column('problem_pddl', sa.Text(), nullable=False),
        sa.Column('execution_status', sa.String(length=16), nullable=True),
        sa.Column('trace', JSON_DOCUMENT, nullable=True),
        sa.Column('cancel_requested', sa.Boolean(), nullable=False),
        sa.Column('worker_pid', sa.Integer(), nullable=True),
        sa.Column('worker_host', sa.String(length=255), nullable=True),
        sa.Column('heartbeat_at', sa.DateTime(timezone=True), nullable=True),
        sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
        sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint("status IN ('solved', 'unsolvable', 'timeout')",
                           name=op.f('ck_plan_status')),
        sa.CheckConstraint(
            "execution_status IS NULL OR execution_status IN ('queued', 'running', 'done', "
            "'failed', 'cancelled', 'interrupted')", name=op.f('ck_plan_execution_status')),
        sa.ForeignKeyConstraint(['environment_id'], ['environment.id'],
                                name=op.f('fk_plan_environment_id_environment'),
                                ondelete='RESTRICT'),
        sa.ForeignKeyConstraint(['parent_id'], ['plan.id'], name=op.f('fk_plan_parent_id_plan'),
                                ondelete='SET NULL'),
        sa.PrimaryKeyConstraint('id', name=op.f('pk_plan')),
    )
    op.create_index(op.f('ix_plan_environment_id'), 'plan', ['environment_id'], unique=False)


def downgrade() -> None:
    op.drop_index(op.f('ix_plan_environment_id'), table_name='plan')
    op.drop_table('plan')
