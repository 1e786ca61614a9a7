"""Design review of a gripper: what is worth a second look (``lint``) and link-outline interference (shapely).

Above the engine and the analysis layer; used by ``tendon check`` and the reports' tables.
"""
