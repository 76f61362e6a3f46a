from ripna_events.geometry.conflict import LawView as LawView
from ripna_events.geometry.conflict import Search as Search
from ripna_events.geometry.conflict import _first_conflict as _first_conflict
from ripna_events.geometry.conflict import law_view as law_view
from ripna_events.geometry.conflict import tick_index as tick_index
