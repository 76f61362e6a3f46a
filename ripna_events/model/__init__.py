"""The model: what is simulated and what is measured, independent of how it is flown.

- :mod:`.params`: the paper's parameters, their units, ranges and the law options blocks;
- :mod:`.scenario`: the random-flights test case and fixed scenario files;
- :mod:`.metrics`: the near-miss and efficiency metrics and their intervals;
- :mod:`.bluesky`: BlueSky scenario files (``.scn``), read into scenario records and written.

These modules import nothing from the package but each other (``scenario`` reads
``bluesky`` and ``params``); the laws, the engines and the application build on them.
"""

__all__: list[str] = []  # a folder of modules: import them by name
