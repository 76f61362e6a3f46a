from ripna_events.geometry.conflict import _first_conflict as _first_conflict
from ripna_events.geometry.conflict import tick_index as tick_index
