"""Stored results, read-only: their schema, readers, FTE targets and dominance (below specs/ and studies/).

Modules
-------
schema : the columns of every results table, their types, the gripper metadata keys.
read : the readers of stored tables and metadata, each checked as it is read.
data : a study's stored results loaded and checked, with the gripper they carry.
targets : FTE targets of runtime-to-target and when runs first reach them.
pareto : dominance among stored designs.
"""
