"""Ground truth per object (and pair), background learning runs, experiments of a run, events.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-13
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0003'
down_revision: str | None = '0002'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here, not imported, so that this migration never changes.
JSON_DOCUMENT = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def upgrade() -> None:
    op.create_table('event',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('kind', sa.String(length=64), nullable=False),
    sa.Column('payload', JSON_DOCUMENT, nullable=False),
    sa.Column('at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_event'))
    )
    op.create_index(op.f('ix_event_kind'), 'event', ['kind'], unique=False)
    op.create_table('run',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('environment_id', sa.Integer(), nullable=False),
    sa.Column('actor_id', sa.Integer(), nullable=False),
    sa.Column('strategy', sa.String(length=32), nullable=False),
    sa.Column('executor', sa.String(length=32), nullable=False),
    sa.Column('max_experiments', sa.Integer(), nullable=False),
    sa.Column('min_gain', sa.Double(), nullable=False),
    sa.Column('noise', sa.Double(), nullable=False),
    sa.Column('seed', sa.Integer(), nullable=False),
    sa.Column('status', sa.String(length=16), nullable=False),
    sa.Column('cancel_requested', sa.Boolean(), nullable=False),
    sa.Column('experiments_done', sa.Integer(), nullable=False),
    sa.Column('last_gain', sa.Double(), nullable=True),
    sa.Column('result', JSON_DOCUMENT, nullable=True),
    sa.Column('error', sa.Text(), nullable=True),
    sa.Column('worker_pid', sa.Integer(), nullable=True),
    sa.Column('worker_host', sa.String(length=255), nullable=True),
    sa.Column('pace_seconds', sa.Double(), nullable=False),
    sa.Column('heartbeat_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("status IN ('queued', 'running', 'done', 'cancelled', 'interrupted', 'failed')", name=op.f('ck_run_status')),
    sa.ForeignKeyConstraint(['actor_id'], ['actor.id'], name=op.f('fk_run_actor_id_actor'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['environment_id'], ['environment.id'], name=op.f('fk_run_environment_id_environment'), ondelete='RESTRICT'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_run'))
    )
    op.create_table('ground_truth',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('affordance_id', sa.Integer(), nullable=False),
    sa.Column('tool_id', sa.Integer(), nullable=False),
    sa.Column('affected_id', sa.Integer(), nullable=True),
    sa.Column('label', sa.Boolean(), nullable=False),
    sa.Column('rate', sa.Double(), nullable=True),
    sa.Column('source', sa.String(length=64), nullable=False),
    sa.ForeignKeyConstraint(['affected_id'], ['object.id'], name=op.f('fk_ground_truth_affected_id_object'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['affordance_id'], ['affordance.id'], name=op.f('fk_ground_truth_affordance_id_affordance'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['tool_id'], ['object.id'], name=op.f('fk_ground_truth_tool_id_object'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_ground_truth')),
    sa.UniqueConstraint('affordance_id', 'tool_id', 'affected_id', name=op.f('uq_ground_truth_affordance_id_tool_id_affected_id'))
    )
    with op.batch_alter_table('ground_truth', schema=None) as batch_op:
        batch_op.create_index('ix_ground_truth_tool_id', ['tool_id'], unique=False)

    with op.batch_alter_table('experiment', schema=None) as batch_op:
        batch_op.add_column(sa.Column('run_id', sa.Integer(), nullable=True))
        batch_op.create_index(batch_op.f('ix_experiment_run_id'), ['run_id'], unique=False)
        batch_op.create_foreign_key(batch_op.f('fk_experiment_run_id_run'), 'run', ['run_id'], ['id'], ondelete='SET NULL')



def downgrade() -> None:
    with op.batch_alter_table('experiment', schema=None) as batch_op:
        batch_op.drop_constraint(batch_op.f('fk_experiment_run_id_run'), type_='foreignkey')
        batch_op.drop_index(batch_op.f('ix_experiment_run_id'))
        batch_op.drop_column('run_id')

    with op.batch_alter_table('ground_truth', schema=None) as batch_op:
        batch_op.drop_index('ix_ground_truth_tool_id')

    op.drop_table('ground_truth')
    op.drop_table('run')
    op.drop_index(op.f('ix_event_kind'), table_name='event')
    op.drop_table('event')
