from ripna_events.geometry.approach import _min_separation as _min_separation
from ripna_events.geometry.approach import arrival as arrival
from ripna_events.geometry.approach import crossings_of as crossings_of
