"""Stored results, read-only: their schema, readers, FTE targets and dominance (below specs/ and studies/).

Modules
-------
schema : the columns of every results table, their types, the gripper metadata keys.
read : the readers of stored tables and metadata, each checked as it is read.
folder : one study's results folder (tables, gripper, completeness, best run), the one reader of it.
data : studies' stored results loaded and checked together, with the gripper they carry.
targets : FTE targets of runtime-to-target and when runs first reach them.
pareto : dominance among stored designs.
"""
