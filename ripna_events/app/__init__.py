"""The application layer: what a user runs on top of the engines.

- :mod:`.cli`: the command line (``python -m ripna_events.run``);
- :mod:`.flags`: its flags and the parameters they set;
- :mod:`.runner`: one run, many runs on a process pool or Dask, and their summary;
- :mod:`.store`: the resumable sweep file;
- :mod:`.report`: the table's formatting;
- :mod:`.progress`: progress lines on stderr;
- :mod:`.replay`, :mod:`.viewer` and :mod:`.movie`: the exact incidents of a recorded run,
  its HTML replay page and its movie;
- :mod:`.scn`: the options of BlueSky scenario files; :mod:`.faults`: the output faults;
- :mod:`.cluster`: the sweep on a Dask cluster.
"""

__all__: list[str] = []  # a folder of modules: import them by name
