"""Learning workflow: beliefs, pools, models, pool history, experiments, idempotency keys.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0002'
down_revision: str | None = '0001'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here, not imported, so that this migration never changes.
JSON_DOCUMENT = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")
BIG_ID = sa.BigInteger().with_variant(sa.Integer(), "sqlite")


def upgrade() -> None:
    op.create_table('idempotency_key',
    sa.Column('key', sa.String(length=128), nullable=False),
    sa.Column('scope', sa.String(length=128), nullable=False),
    sa.Column('request_hash', sa.String(length=64), nullable=False),
    sa.Column('status_code', sa.Integer(), nullable=False),
    sa.Column('response', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('key', name=op.f('pk_idempotency_key'))
    )
    op.create_table('belief',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('affordance_id', sa.Integer(), nullable=False),
    sa.Column('epsilon', sa.Double(), nullable=False),
    sa.Column('threshold', sa.Double(), nullable=False),
    sa.Column('floor', sa.Double(), nullable=False),
    sa.Column('version', sa.Integer(), nullable=False),
    sa.Column('evidence', sa.Integer(), nullable=False),
    sa.Column('universe', JSON_DOCUMENT, nullable=False),
    sa.Column('state', sa.LargeBinary(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['affordance_id'], ['affordance.id'], name=op.f('fk_belief_affordance_id_affordance'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_belief')),
    sa.UniqueConstraint('affordance_id', name=op.f('uq_belief_affordance_id'))
    )
    op.create_table('pool',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('affordance_id', sa.Integer(), nullable=False),
    sa.Column('belief_id', sa.Integer(), nullable=False),
    sa.Column('role', sa.String(length=16), nullable=False),
    sa.Column('options', JSON_DOCUMENT, nullable=False),
    sa.Column('power_set', sa.BigInteger(), nullable=False),
    sa.Column('salient_super_set', sa.BigInteger(), nullable=False),
    sa.Column('consistent', sa.BigInteger(), nullable=False),
    sa.Column('size', sa.BigInteger(), nullable=False),
    sa.Column('entropy_bits', sa.Double(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("role IN ('tool', 'affected', 'relation')", name=op.f('ck_pool_role')),
    sa.ForeignKeyConstraint(['affordance_id'], ['affordance.id'], name=op.f('fk_pool_affordance_id_affordance'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['belief_id'], ['belief.id'], name=op.f('fk_pool_belief_id_belief'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_pool')),
    sa.UniqueConstraint('affordance_id', 'role', name=op.f('uq_pool_affordance_id_role'))
    )
    op.create_index(op.f('ix_pool_belief_id'), 'pool', ['belief_id'], unique=False)
    op.create_table('experiment',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('affordance_id', sa.Integer(), nullable=False),
    sa.Column('environment_id', sa.Integer(), nullable=True),
    sa.Column('tool_id', sa.Integer(), nullable=True),
    sa.Column('affected_id', sa.Integer(), nullable=True),
    sa.Column('ideal', JSON_DOCUMENT, nullable=True),
    sa.Column('strategy', sa.String(length=32), nullable=False),
    sa.Column('mode', sa.String(length=16), nullable=False),
    sa.Column('gain', sa.Double(), nullable=False),
    sa.Column('p_success', sa.Double(), nullable=False),
    sa.Column('informs', JSON_DOCUMENT, nullable=False),
    sa.Column('belief_version', sa.Integer(), nullable=False),
    sa.Column('status', sa.String(length=16), nullable=False),
    sa.Column('claimed_by_id', sa.Integer(), nullable=True),
    sa.Column('lease_expires_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('action_id', sa.Integer(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("status IN ('proposed', 'claimed', 'done', 'cancelled')", name=op.f('ck_experiment_status')),
    sa.ForeignKeyConstraint(['action_id'], ['action.id'], name=op.f('fk_experiment_action_id_action'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['affected_id'], ['object.id'], name=op.f('fk_experiment_affected_id_object'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['affordance_id'], ['affordance.id'], name=op.f('fk_experiment_affordance_id_affordance'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['claimed_by_id'], ['actor.id'], name=op.f('fk_experiment_claimed_by_id_actor'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['environment_id'], ['environment.id'], name=op.f('fk_experiment_environment_id_environment'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['tool_id'], ['object.id'], name=op.f('fk_experiment_tool_id_object'), ondelete='RESTRICT'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_experiment'))
    )
    op.create_index('ix_experiment_status_gain', 'experiment', ['status', 'gain'], unique=False)
    op.create_table('model',
    sa.Column('id', BIG_ID, nullable=False),
    sa.Column('pool_id', sa.Integer(), nullable=False),
    sa.Column('flat_index', sa.BigInteger(), nullable=False),
    sa.ForeignKeyConstraint(['pool_id'], ['pool.id'], name=op.f('fk_model_pool_id_pool'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_model')),
    sa.UniqueConstraint('pool_id', 'flat_index', name=op.f('uq_model_pool_id_flat_index'))
    )
    op.create_table('pool_history',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('pool_id', sa.Integer(), nullable=False),
    sa.Column('experiment_id', sa.Integer(), nullable=True),
    sa.Column('event', sa.String(length=32), nullable=False),
    sa.Column('size', sa.BigInteger(), nullable=False),
    sa.Column('entropy_bits', sa.Double(), nullable=False),
    sa.Column('at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['experiment_id'], ['experiment.id'], name=op.f('fk_pool_history_experiment_id_experiment'), ondelete='SET NULL'),
    sa.ForeignKeyConstraint(['pool_id'], ['pool.id'], name=op.f('fk_pool_history_pool_id_pool'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_pool_history'))
    )
    op.create_index(op.f('ix_pool_history_pool_id'), 'pool_history', ['pool_id'], unique=False)



def downgrade() -> None:
    op.drop_index(op.f('ix_pool_history_pool_id'), table_name='pool_history')
    op.drop_table('pool_history')
    op.drop_table('model')
    op.drop_index('ix_experiment_status_gain', table_name='experiment')
    op.drop_table('experiment')
    op.drop_index(op.f('ix_pool_belief_id'), table_name='pool')
    op.drop_table('pool')
    op.drop_table('belief')
    op.drop_table('idempotency_key')
