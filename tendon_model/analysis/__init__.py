"""Problems as data and uncertainty: what a study optimises, robust objectives, uncertain parameters, Sobol indices.

Above the engine (:mod:`tendon_model.model`), below stored results; SciPy and SALib are imported here,
inside the functions that need them, never by the engine.

- ``uncertainty``: uncertain parameters and the model function of a gripper's samples;
- ``sobol``: Sobol samples and indices (SALib, SciPy);
- ``robust``: robust objectives (quantiles over fixed samples);
- ``objectives``: what a study optimises and constrains, as data, and its values.
"""
