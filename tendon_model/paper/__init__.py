"""The paper's own numbers: calibration of what it leaves out, and the reproduction of what it publishes.

- ``calibration``: fit the parameters the paper does not give to the efficiencies it publishes;
- ``reproduction``: every number the paper publishes next to what the model gives (``reproduction.md``);
- ``grippers``: which grippers are the paper's (the reports keep its sections for those only).
"""
