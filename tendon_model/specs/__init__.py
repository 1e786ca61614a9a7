"""Everything the tool reads from files (TOML, CSV, parquet designs), checked with file and key path.

- ``fields``: the key checks every file parser shares; ``algorithms``: the method registry (data);
- ``grippers``: gripper files and the shipped presets; ``problems``: objectives, constraints and
  uncertain parameters of a study or analysis file; ``designs``: the designs ``--design`` names;
- ``study``: study files and their task list; ``analysis``: sensitivity analysis files.
"""
