"""The model: what is simulated and what is measured, independent of how it is flown.

- :mod:`.params`: the paper's parameters and the law options blocks they hold, by name;
- :mod:`.ranges`: the shared parameters' ranges, units and choices, the check of a value;
- :mod:`.options`: the base of a law's options block;
- :mod:`.scenario`: the random-flights test case and fixed scenario files;
- :mod:`.metrics`: the near-miss and efficiency metrics and their intervals;
- :mod:`.bluesky`: BlueSky scenario files (``.scn``), read into scenario records and written;
- :mod:`.earth`: the ISA atmosphere, airspeeds and the local plane that ``bluesky`` uses.

These modules import nothing from the package but each other (``scenario`` reads
``bluesky`` and ``params``; ``params`` re-exports the names of ``ranges`` and
``options``, ``bluesky`` those of ``earth``); the laws, the engines and the application
build on them.
"""

__all__: list[str] = []  # a folder of modules: import them by name
