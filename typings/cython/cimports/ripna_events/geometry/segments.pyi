from ripna_events.geometry.segments import Record as Record
from ripna_events.geometry.segments import Track as Track
from ripna_events.geometry.segments import fields as fields
from ripna_events.geometry.segments import record as record
from ripna_events.geometry.segments import segment_from_state as segment_from_state
from ripna_events.geometry.segments import track_of as track_of
from ripna_events.geometry.segments import wrap_angle as wrap_angle
